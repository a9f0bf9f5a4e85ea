use std::fmt;
use std::sync::Arc;

use ttf_parser::name_id;

use crate::TextError;

/// The container a font's bytes came in, sniffed from their first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FontFormat {
    /// sfnt with `glyf` outlines (quadratic), or any sfnt not tagged `OTTO`.
    TrueType,
    /// sfnt tagged `OTTO`: CFF or CFF2 outlines (cubic).
    OpenTypeCff,
    /// A TrueType/OpenType collection (`ttcf`).
    Collection,
    /// WOFF 1.0 (`wOFF`): zlib-compressed sfnt tables.
    Woff,
    /// WOFF 2.0 (`wOF2`): Brotli-compressed, transformed sfnt tables.
    Woff2,
}

impl FontFormat {
    /// Recognises the format from the magic number, or `None`.
    pub fn sniff(bytes: &[u8]) -> Option<FontFormat> {
        match bytes.get(..4)? {
            [0, 1, 0, 0] | b"true" => Some(FontFormat::TrueType),
            b"OTTO" => Some(FontFormat::OpenTypeCff),
            b"ttcf" => Some(FontFormat::Collection),
            b"wOFF" => Some(FontFormat::Woff),
            b"wOF2" => Some(FontFormat::Woff2),
            _ => None,
        }
    }
}

type Data = Arc<dyn AsRef<[u8]> + Send + Sync>;

/// A parsed font face: its (decompressed) sfnt bytes and face index. Cheap to clone.
#[derive(Clone)]
pub struct Font {
    data: Data,
    index: u32,
    format: FontFormat,
    family: Arc<str>,
    full_name: Arc<str>,
}

impl Font {
    /// Reads TTF, OTF, TTC (face `index`), WOFF or WOFF2 bytes. `index` must be 0 unless
    /// the data is a collection.
    pub fn from_bytes(bytes: Vec<u8>, index: u32) -> Result<Font, TextError> {
        let format = sniff(&bytes)?;
        let sfnt = match format {
            FontFormat::Woff => {
                check_woff1(&bytes)?;
                wuff::decompress_woff1(&bytes).map_err(|_| invalid("the WOFF data is corrupt or truncated"))?
            }
            FontFormat::Woff2 => {
                wuff::decompress_woff2(&bytes).map_err(|_| invalid("the WOFF2 data is corrupt or truncated"))?
            }
            _ => bytes,
        };
        Font::new(Arc::new(sfnt), index, format)
    }

    /// Like [`Font::from_bytes`] without copying uncompressed data (for `include_bytes!`).
    pub fn from_static(bytes: &'static [u8], index: u32) -> Result<Font, TextError> {
        match sniff(bytes)? {
            FontFormat::Woff | FontFormat::Woff2 => Font::from_bytes(bytes.to_vec(), index),
            format => Font::new(Arc::new(bytes), index, format),
        }
    }

    fn new(data: Data, index: u32, format: FontFormat) -> Result<Font, TextError> {
        let bytes = (*data).as_ref();
        crate::tables::check_table_directories(bytes)?;
        if let Some(n) = ttf_parser::fonts_in_collection(bytes) {
            // ttf-parser asserts (in debug builds) that the offset table fits in 4 GB; a
            // corrupt font count must be an error before that.
            if 12 + 4 * u64::from(n) > bytes.len() as u64 {
                return Err(invalid(format!("the collection says it has {n} faces but is truncated")));
            }
            if index >= n {
                return Err(invalid(format!("face index {index} is out of range: the collection has {n} faces")));
            }
        } else if index != 0 {
            return Err(invalid(format!("face index {index} given, but the data is a single font, not a collection")));
        }
        let face = crate::layout::guard(|| {
            ttf_parser::Face::parse(bytes, index).map_err(|e| invalid(format!("cannot parse the font: {e}")))
        })?;
        // Reject fonts whose layout tables the shaper cannot even load.
        crate::layout::guard(|| {
            rustybuzz::Face::from_face(face.clone());
            Ok(())
        })?;
        if face.tables().cmap.is_none() {
            return Err(invalid("the font has no character map (cmap table)"));
        }
        if face.units_per_em() == 0 {
            return Err(invalid("the font's units per em is 0"));
        }
        let family = name(&face, &[name_id::TYPOGRAPHIC_FAMILY, name_id::FAMILY]).unwrap_or_else(|| "Unnamed".into());
        let full_name = name(&face, &[name_id::FULL_NAME]).unwrap_or_else(|| family.clone());
        Ok(Font { data, index, format, family: family.into(), full_name: full_name.into() })
    }

    /// The family name (typographic family if the font has one), e.g. "Inter".
    pub fn family_name(&self) -> String {
        self.family.to_string()
    }

    /// The full face name, e.g. "Inter Bold".
    pub fn full_name(&self) -> String {
        self.full_name.to_string()
    }

    /// Whether the font maps `c` to a glyph (other than `.notdef`).
    pub fn has_char(&self, c: char) -> bool {
        self.face().glyph_index(c).is_some_and(|g| g.0 != 0)
    }

    /// The sfnt bytes (decompressed if the font came as WOFF/WOFF2).
    pub fn data(&self) -> &[u8] {
        (*self.data).as_ref()
    }

    /// Which face of a collection this is (0 for a single-face font).
    pub fn face_index(&self) -> u32 {
        self.index
    }

    /// The container the font was loaded from.
    pub fn format(&self) -> FontFormat {
        self.format
    }

    /// Font units per em (the grid glyph outlines are drawn on, commonly 1000 or 2048).
    pub fn units_per_em(&self) -> u16 {
        self.face().units_per_em()
    }

    /// The parsed face. Parsing succeeded in the constructor, and the bytes are immutable.
    pub(crate) fn face(&self) -> ttf_parser::Face<'_> {
        ttf_parser::Face::parse(self.data(), self.index).expect("font was validated on load")
    }
}

impl fmt::Debug for Font {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Font")
            .field("full_name", &self.full_name)
            .field("index", &self.index)
            .field("format", &self.format)
            .field("bytes", &self.data().len())
            .finish()
    }
}

impl PartialEq for Font {
    /// Same bytes (by identity) and face.
    fn eq(&self, other: &Font) -> bool {
        std::ptr::eq(self.data().as_ptr(), other.data().as_ptr()) && self.index == other.index
    }
}

fn sniff(bytes: &[u8]) -> Result<FontFormat, TextError> {
    FontFormat::sniff(bytes).ok_or_else(|| {
        let head: String = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        invalid(format!(
            "not a TTF, OTF, TTC, WOFF or WOFF2 font (the data starts with {})",
            if head.is_empty() { "nothing".into() } else { format!("0x{head}") }
        ))
    })
}

/// Largest font a WOFF 1.0 file may unpack to.
const MAX_WOFF1_SFNT: u64 = 64 * 1024 * 1024;

/// WOFF 1.0 gives each table's unpacked size, and the decoder allocates that up front: bound it
/// by zlib's largest expansion (about 1032:1) and [`MAX_WOFF1_SFNT`] in all, so that a few
/// bytes cannot ask for gigabytes (WOFF2's decoder has such bounds of its own).
fn check_woff1(bytes: &[u8]) -> Result<(), TextError> {
    let truncated = || invalid("the WOFF data is corrupt or truncated");
    let u32_at = |i: usize| {
        bytes.get(i..i + 4).map(|b| u64::from(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))).ok_or_else(truncated)
    };
    let tables = bytes.get(12..14).map(|b| u16::from_be_bytes([b[0], b[1]])).ok_or_else(truncated)?;
    let mut total = 0;
    for i in 0..usize::from(tables) {
        let entry = 44 + 20 * i;
        let (packed, unpacked) = (u32_at(entry + 8)?, u32_at(entry + 12)?);
        if unpacked > packed.saturating_mul(1032) + 64 {
            return Err(invalid(format!(
                "the WOFF data is corrupt: a {packed}-byte table claims to unpack to {unpacked} bytes"
            )));
        }
        total += unpacked;
    }
    if total > MAX_WOFF1_SFNT {
        return Err(invalid(format!(
            "the WOFF font unpacks to {} MB; the limit is {} MB",
            total >> 20,
            MAX_WOFF1_SFNT >> 20
        )));
    }
    Ok(())
}

fn invalid(msg: impl Into<String>) -> TextError {
    TextError::InvalidFont(msg.into())
}

/// The first name with one of `ids` (in order of preference) that decodes, English first.
fn name(face: &ttf_parser::Face<'_>, ids: &[u16]) -> Option<String> {
    let names: Vec<_> = face.names().into_iter().collect();
    ids.iter().find_map(|&id| {
        let mut candidates: Vec<_> = names.iter().filter(|n| n.name_id == id).collect();
        // Windows en-US first, then anything that decodes.
        candidates.sort_by_key(|n| n.language_id != 0x0409);
        candidates.iter().find_map(|n| n.to_string()).filter(|s| !s.trim().is_empty())
    })
}
