"""The Python module against the pipeline: run by scripts/test-python.sh on an installed wheel."""

import json
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import wakey


@pytest.fixture(scope="module")
def gif():
    return wakey.sample_gif()


@pytest.fixture(scope="module")
def anim(gif):
    return wakey.run(gif, "Hi", keypoints=6)


def test_sample_is_a_gif(gif):
    assert gif[:6] == b"GIF89a"
    assert len(gif) > 1000


def test_arrays_have_the_documented_shapes(anim):
    f = anim.frame_count
    assert f > 2
    assert anim.keypoints.shape == (f, 6, 2)
    assert anim.keypoints.dtype == np.float64
    m = anim.rest.shape[0]
    assert anim.points.shape == (f, m, 2)
    assert anim.glyphs.shape == (m,)
    assert set(anim.glyphs.tolist()) == {0, 1}  # "H" and "i"
    assert anim.delays_ms.shape == (f,)
    assert np.isfinite(anim.points).all()
    # The text moves with the character: some control point leaves its rest position.
    assert np.abs(anim.points - anim.points[0]).max() > 1.0
    assert "Hi" in repr(anim)


def test_animate_writes_a_file_or_returns_bytes(gif, tmp_path):
    out = tmp_path / "hi.gif"
    assert wakey.animate(gif=gif, text="Hi", output=out, keypoints=6) is None
    data = out.read_bytes()
    assert data[:6] == b"GIF89a"
    assert wakey.animate(gif, "Hi", keypoints=6) == data, "the same job gives the same bytes"
    svg = wakey.animate(gif, "Hi", format="svg")
    assert b"<svg" in svg[:200]
    lottie = json.loads(wakey.animate(gif, "Hi", format="lottie"))
    assert "layers" in lottie


def test_gif_from_a_path(gif, tmp_path):
    p = tmp_path / "sample.gif"
    p.write_bytes(gif)
    a = wakey.run(p, "Hi", keypoints=6)
    b = wakey.run(str(p), "Hi", keypoints=6)
    np.testing.assert_array_equal(a.points, b.points)


def test_parameters_by_name_change_the_result(gif, anim):
    stiff = wakey.run(gif, "Hi", keypoints=6, alpha=50.0)
    loose = wakey.run(gif, "Hi", keypoints=6, alpha=0)
    # α reaches the deformation: each value gives other control points (with the glyph
    # guards on, neither the motion nor the shape error is ordered by α on this small GIF).
    assert not np.allclose(stiff.points, loose.points)
    assert not np.allclose(stiff.points, anim.points)
    assert np.ptp(wakey.run(gif, "Hi", size=40).rest, axis=0)[0] < np.ptp(anim.rest, axis=0)[0]
    # numpy scalars are numbers too
    wakey.run(gif, "Hi", keypoints=np.int64(6), alpha=np.float32(2))
    d = wakey.parameters()
    for name in ("alpha", "e", "neighbors", "keypoints", "color", "text", "font"):
        assert name in d
    assert d["alpha"] == 2.0


def test_bad_parameters_name_the_parameter_value_and_range(gif):
    with pytest.raises(wakey.ParameterError, match="colour") as e:
        wakey.run(gif, "Hi", colour="red")
    assert e.value.name == "colour" and "color" in e.value.expected
    with pytest.raises(wakey.ParameterError) as e:
        wakey.run(gif, "Hi", alpha="lots")
    assert (e.value.name, e.value.value) == ("alpha", "'lots'")
    assert "number" in e.value.expected
    with pytest.raises(wakey.ParameterError) as e:
        wakey.animate(gif=gif, text="Hi", neighbors=0)
    assert (e.value.name, e.value.value) == ("neighbors", "0")
    assert "1 to 32" in e.value.expected and "neighbors" in str(e.value)
    with pytest.raises(wakey.ParameterError, match="mode"):
        wakey.run(gif, "Hi", mode="sideways")
    with pytest.raises(wakey.ParameterError, match="color"):
        wakey.run(gif, "Hi", color="nope")
    assert issubclass(wakey.ParameterError, wakey.WakeyError)


def test_every_schema_parameter_is_a_keyword(gif):
    schema = wakey.schema()
    names = [p["name"] for p in schema]
    assert {"alpha", "e", "neighbors", "keypoints", "max_glyph_lean", "color"} <= set(names)
    defaults = wakey.parameters()
    assert set(defaults) == set(names) | {"text", "font"}
    # Each parameter at its default is accepted by keyword and changes nothing.
    base = wakey.run(gif, "Hi", keypoints=4)
    every = {p["name"]: p["default"] for p in schema}
    every["keypoints"] = 4
    same = wakey.run(gif, "Hi", **every)
    assert same.to_json() == base.to_json()
    # camelCase works as in the wasm options.
    a = wakey.run(gif, "Hi", keypoints=4, maxGlyphLean=12)
    b = wakey.run(gif, "Hi", keypoints=4, max_glyph_lean=12)
    assert a.to_json() == b.to_json()
    assert json.loads(a.to_json())["params"]["max_glyph_lean"] == 12


def test_bad_input_is_a_clear_error(gif, tmp_path):
    with pytest.raises(wakey.WakeyError, match="GIF"):
        wakey.run(b"GIF89a garbage", "Hi")
    with pytest.raises(wakey.WakeyError):
        wakey.run(gif, "   ")
    with pytest.raises(wakey.WakeyError, match="format"):
        wakey.animate(gif, "Hi", tmp_path / "x.bmp")
    with pytest.raises(FileNotFoundError):
        wakey.run(tmp_path / "missing.gif", "Hi")
    with pytest.raises(TypeError):
        wakey.run(gif, "Hi", alpha=object())
    with pytest.raises(wakey.WakeyError, match="shape"):
        wakey.run(gif, "Hi", tracks=np.zeros((3, 2)))
    assert issubclass(wakey.WakeyError, ValueError)


def test_edited_control_points_render(anim, tmp_path):
    pts = anim.points.copy()
    pts[:, :, 1] += 10.0  # everything 10 px down
    edited = anim.with_points(pts)
    np.testing.assert_allclose(edited.points, pts)
    np.testing.assert_allclose(anim.points, pts - [0.0, 10.0], atol=1e-9)  # the original is unchanged
    project = json.loads(edited.to_json())
    assert len(project["point_offsets"]) == pts.shape[0] * pts.shape[1]
    back = wakey.Animation.from_json(edited.to_json())
    np.testing.assert_allclose(back.points, pts)
    with pytest.raises(wakey.WakeyError, match="needs the GIF"):
        back.with_keypoints(back.keypoints)
    edited.save(tmp_path / "edited.svg")
    assert (tmp_path / "edited.svg").read_bytes().startswith((b"<svg", b"<?xml"))
    with pytest.raises(wakey.WakeyError):
        anim.with_points(pts[:, :-1])
    bad = pts.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(wakey.WakeyError):
        anim.with_points(bad)


def test_edited_key_points_render_again(gif, anim):
    # The project keeps key points to 3 decimals, so the same points give nearly the same text.
    same = anim.with_keypoints(anim.keypoints)
    np.testing.assert_allclose(same.points, anim.points, atol=0.05)
    kp = anim.keypoints.copy()
    kp[1:, :, 0] += 8.0  # the character shifted right after frame 1
    moved = anim.with_keypoints(kp)
    np.testing.assert_allclose(moved.points[0], anim.points[0], atol=0.05)
    shift = (moved.points[1:] - anim.points[1:])[:, :, 0].mean()
    assert shift > 1.0
    np.testing.assert_allclose(moved.keypoints, kp, atol=1e-3)
    # A project reopened with its GIF edits the same way.
    again = wakey.Animation.from_json(anim.to_json(), gif=gif).with_keypoints(kp)
    np.testing.assert_allclose(again.points, moved.points)
    # Key points from elsewhere replace the tracker in run().
    held = np.repeat(anim.keypoints[:1], anim.frame_count, axis=0)
    still = wakey.run(gif, "Hi", tracks=held)
    assert np.abs(still.points - still.points[0]).max() < 1e-4, "held key points leave the text still"


def test_track_matches_run(gif, anim):
    kp = wakey.track(gif, keypoints=6)
    np.testing.assert_allclose(kp, anim.keypoints, atol=1e-3)


def test_render_frame_is_rgba(anim):
    img = anim.render_frame(1)
    w, h = anim.size
    assert img.shape == (h, w, 4) and img.dtype == np.uint8
    # dark text on white
    assert img[..., :3].min() < 100 and img[..., :3].max() == 255
    with pytest.raises(wakey.WakeyError):
        anim.render_frame(anim.frame_count)


def test_fonts_and_their_licences(gif):
    assert wakey.fonts()[0] == "inter"
    for name in wakey.fonts():
        text = wakey.font_license(name)
        assert "SIL OPEN FONT LICENSE Version 1.1" in text
    with pytest.raises(wakey.WakeyError):
        wakey.font_license("comic")
    a = wakey.run(gif, "Hi", font="akronim")
    assert json.loads(a.to_json())["font"]["source"] == "bundled:akronim"
    assert "gif" in wakey.formats() and "lottie" in wakey.formats()


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed: MP4 output not tested")
def test_mp4_through_ffmpeg(anim):
    mp4 = anim.encode("mp4")
    assert mp4[4:8] == b"ftyp"


def test_apng_webp_and_video_drive_like_the_gif(gif, tmp_path):
    """Any driving format, told apart by its first bytes: APNG and WebP give the GIF's key
    points exactly (lossless), an H.264 MP4 within 2 px on average (ffmpeg makes both)."""
    if shutil.which("ffmpeg") is None:
        pytest.fail("ffmpeg is not installed (scripts/setup.sh installs it)")
    src = tmp_path / "s.gif"
    src.write_bytes(gif)
    base = wakey.run(gif, "Hi").keypoints
    for name, args, bar in [
        ("s.apng", ["-f", "apng", "-plays", "0"], 1e-9),
        ("s.mp4", ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "12"], 2.0),
    ]:
        subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", str(src), *args, str(tmp_path / name)], check=True)
        kp = wakey.run(tmp_path / name, "Hi").keypoints
        assert kp.shape == base.shape, name
        gap = np.linalg.norm(kp - base, axis=2).mean()
        assert gap <= bar, f"{name}: key points {gap:.2f} px from the GIF's"
    with pytest.raises(wakey.WakeyError, match="WebP"):
        wakey.run(b"RIFF\x10\x00\x00\x00WEBPVP8X" + bytes(20), "Hi")


def test_the_ten_line_script(tmp_path):
    """The install bar: a short script animates the sample and reads the key points."""
    script = textwrap.dedent(
        """
        import numpy as np, wakey
        anim = wakey.run(wakey.sample_gif(), "Hello")
        kp = anim.keypoints
        assert isinstance(kp, np.ndarray) and kp.shape[1:] == (10, 2)
        anim.save("hello.gif")
        print(kp.shape, anim.points.shape)
        """
    )
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "hello.gif").read_bytes()[:6] == b"GIF89a"


# ---- one schema, every surface: Python against the CLI, byte for byte ----

REPO = __import__("pathlib").Path(__file__).resolve().parents[3]


def _cli():
    import os

    exe = os.environ.get("WAKEY_BIN") or str(REPO / "target" / "debug" / "wakey")
    if not os.path.exists(exe):
        pytest.fail(f"this test compares with the wakey CLI, which is not at {exe}: build it (scripts/test.sh does) or set WAKEY_BIN")
    return exe


def _random_value(rng, p):
    """A valid value for a schema entry, rounded to two decimals like the Rust schema test."""
    special = {"size": (24, 120), "letter_spacing": (-4, 10), "line_height": (0.8, 2), "margin": (0, 40),
               "max_glyph_offset": (0.02, 0.3), "max_glyph_turn": (2, 30), "densify": (0.01, 0.3),
               "keypoints": (4, 14), "neighbors": (1, 12)}
    if p["off"] is not None and rng.random() < 0.15 and p["type"] != "color":
        return p["off"]
    t = p["type"]
    if t == "float":
        lo, hi = special.get(p["name"]) or ((p["slider"]["min"], p["slider"]["max"]) if p["slider"] else (p["min"], min(p["max"], p["min"] + 10)))
        return min(max(round(lo + (hi - lo) * rng.random(), 2), p["min"]), p["max"])
    if t == "int":
        lo, hi = special.get(p["name"], (p["min"], p["max"]))
        return rng.randint(lo, hi)
    if t == "bool":
        return rng.random() < 0.5
    if t == "auto":
        return rng.choice([None, True, False])
    if t == "choice":
        return rng.choice(p["choices"])
    if t == "color":
        return rng.choice(["white", "transparent", "#fafafa"] if p["name"] == "background" else ["tomato", "#123456", "navy"])
    return p["default"]  # rgb (gif_background): the tracker's own guess


def _random_output(rng, fmt):
    out = {"speed": rng.choice([0.5, 1.25, 2]), "loop": rng.randint(0, 3), "ping_pong": rng.random() < 0.5,
           "fps": rng.choice([None, 10, 24.5]), "trim": rng.choice([None, "1..", "..3", "0..=2"]),
           "gif_palette": rng.choice(["frame", "global"]), "dither": rng.choice(["none", "ordered", "floyd-steinberg"]),
           "matte": rng.choice([None, "#202124"])}
    if fmt == "webp":
        out["quality"] = rng.choice([None, 60])
    if fmt in ("svg", "lottie"):
        out["interpolate"] = rng.random() < 0.5
    return out


def _flags(schema, values):
    by_name = {p["name"]: p for p in schema}
    args = []
    for name, v in values.items():
        p = by_name[name]
        if p["type"] == "bool":
            if v != p["default"]:
                args.append(p["flag"] if not p["default"] else "--no-" + name.replace("_", "-"))
        elif p["type"] == "auto":
            args += [p["flag"], {True: "yes", False: "no"}.get(v, "auto")]
        elif v is not None:
            args += [p["flag"], str(v)]
    return args


def test_python_and_the_cli_agree_byte_for_byte(tmp_path):
    """Ten random settings give the same project file through Python and the CLI, and ten
    random output settings the same encoded file through Animation.encode and wakey render."""
    import random

    cli = _cli()
    schema = wakey.schema()
    gif_path = tmp_path / "sample.gif"
    gif_path.write_bytes(wakey.sample_gif())
    rng = random.Random(17)
    for run in range(10):
        params = {p["name"]: _random_value(rng, p) for p in schema if p["group"] != "output"}
        text = rng.choice(["Hi", "Wakey", "ok\nGo"])
        project = tmp_path / f"run{run}.json"
        cmd = [cli, "animate", "--quiet", "--gif", str(gif_path), "--text", text.replace("\n", "\\n"), "-o", str(project)]
        done = subprocess.run(cmd + _flags(schema, params), capture_output=True, text=True)
        assert done.returncode == 0, (run, params, done.stderr)
        anim = wakey.run(str(gif_path), text, **params)
        assert anim.to_json() == project.read_text(), (run, params)

        fmt = rng.choice(["gif", "apng", "webp", "svg", "lottie", "frames"])
        out = _random_output(rng, fmt)
        file = tmp_path / f"run{run}.out"
        cmd = [cli, "render", "--quiet", str(project), "--format", fmt, "-o", str(file)]
        done = subprocess.run(cmd + _flags(schema, out), capture_output=True, text=True)
        assert done.returncode == 0, (run, fmt, out, done.stderr)
        assert anim.encode(fmt, **out) == file.read_bytes(), (run, fmt, out)


def test_output_parameters_apply_and_are_checked(gif, anim):
    once = anim.encode("gif", loop=1)
    fast = anim.encode("gif", speed=2)
    assert once != anim.encode("gif") and fast != anim.encode("gif")
    # Given to run, they are where encode starts from.
    again = wakey.run(gif, "Hi", keypoints=6, speed=2)
    assert again.encode("gif") == fast
    with pytest.raises(wakey.ParameterError) as e:
        anim.encode("gif", quality=80)
    assert e.value.name == "quality"
    with pytest.raises(wakey.ParameterError) as e:
        anim.encode("gif", alpha=3)
    assert e.value.name == "alpha"
    tgs = anim.encode(preset="telegram")
    assert tgs[:2] == b"\x1f\x8b", "a preset picks its format: .tgs is gzip"
