//! JSON written for people and for size at once: indented for its first few levels, compact
//! below them. A project file's settings read as a pretty-printed file; its frames (millions
//! of control points for a word cloud) take one line each instead of four lines a point.

use std::io;

use serde::Serialize;
use serde_json::ser::Formatter;

/// Serialises `value` indented by two spaces up to `depth` levels of nesting (the top-level
/// object is level 1) and compactly below that.
pub(crate) fn to_string_shallow<T: Serialize>(value: &T, depth: usize, capacity: usize) -> String {
    let mut out = Vec::with_capacity(capacity);
    let mut ser = serde_json::Serializer::with_formatter(&mut out, Shallow { depth: 0, max: depth, has_value: false });
    value.serialize(&mut ser).expect("a project serialises");
    // serde_json writes UTF-8 only.
    String::from_utf8(out).expect("JSON is UTF-8")
}

/// [`to_string_shallow`] written to `w` as it is made, without the whole text in memory
/// (a word cloud's project file is 200 MB). The serialiser's many small writes (a few a
/// coordinate) go to a buffer of its own, so that a `w` behind `dyn Write` is called once
/// a buffer-full.
pub(crate) fn to_writer_shallow<T: Serialize, W: io::Write>(value: &T, depth: usize, w: W) -> io::Result<()> {
    let mut buffered = io::BufWriter::with_capacity(1 << 16, w);
    let mut ser =
        serde_json::Serializer::with_formatter(&mut buffered, Shallow { depth: 0, max: depth, has_value: false });
    value.serialize(&mut ser).map_err(io::Error::other)?;
    io::Write::flush(&mut buffered)
}

/// serde_json's `PrettyFormatter` up to `max` levels, `CompactFormatter` below.
struct Shallow {
    depth: usize,
    max: usize,
    has_value: bool,
}

impl Shallow {
    fn pretty(&self) -> bool {
        self.depth <= self.max
    }

    fn newline<W: ?Sized + io::Write>(&self, w: &mut W, levels: usize) -> io::Result<()> {
        w.write_all(b"\n")?;
        for _ in 0..levels {
            w.write_all(b"  ")?;
        }
        Ok(())
    }

    fn open<W: ?Sized + io::Write>(&mut self, w: &mut W, bracket: &[u8]) -> io::Result<()> {
        self.depth += 1;
        if self.pretty() {
            self.has_value = false;
        }
        w.write_all(bracket)
    }

    fn close<W: ?Sized + io::Write>(&mut self, w: &mut W, bracket: &[u8]) -> io::Result<()> {
        let pretty = self.pretty();
        self.depth -= 1;
        if pretty && self.has_value {
            self.newline(w, self.depth)?;
        }
        w.write_all(bracket)
    }

    fn item<W: ?Sized + io::Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        if self.pretty() {
            if !first {
                w.write_all(b",")?;
            }
            self.newline(w, self.depth)
        } else if first {
            Ok(())
        } else {
            w.write_all(b",")
        }
    }
}

impl Formatter for Shallow {
    fn begin_array<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, b"[")
    }

    fn end_array<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, b"]")
    }

    fn begin_array_value<W: ?Sized + io::Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first)
    }

    fn end_array_value<W: ?Sized + io::Write>(&mut self, _w: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, b"{")
    }

    fn end_object<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, b"}")
    }

    fn begin_object_key<W: ?Sized + io::Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first)
    }

    fn begin_object_value<W: ?Sized + io::Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(if self.pretty() { b": " } else { b":" })
    }

    fn end_object_value<W: ?Sized + io::Write>(&mut self, _w: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::to_string_shallow;

    #[test]
    fn indents_the_first_levels_and_packs_the_rest() {
        let v = json!({"a": 1, "b": {"c": [[1, 2], []], "d": {}}, "e": [], "f": [{"x": 1.5, "y": -2}]});
        let s = to_string_shallow(&v, 2, 0);
        // serde_json's Value keeps keys sorted.
        let want = "{\n  \"a\": 1,\n  \"b\": {\n    \"c\": [[1,2],[]],\n    \"d\": {}\n  },\n  \"e\": [],\n  \"f\": [\n    {\"x\":1.5,\"y\":-2}\n  ]\n}";
        assert_eq!(s, want);
        // The same value, read back.
        assert_eq!(serde_json::from_str::<serde_json::Value>(&s).unwrap(), v);
        // Depth 0 is compact throughout, a large depth is serde_json's own pretty form.
        assert_eq!(to_string_shallow(&v, 0, 0), serde_json::to_string(&v).unwrap());
        assert_eq!(to_string_shallow(&v, 99, 0), serde_json::to_string_pretty(&v).unwrap());
    }
}
