"""Type stubs of the extension module (crates/python/src/lib.rs)."""

import os
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: A GIF: its bytes, or the path of a file.
GifInput = Union[bytes, bytearray, memoryview, str, "os.PathLike[str]"]
#: A font: a bundled name ("inter", "akronim", "noto-sans"), an installed family, a file's
#: path, or the file's bytes (TTF, OTF, TTC, WOFF, WOFF2).
FontInput = Union[str, bytes, bytearray, memoryview, "os.PathLike[str]"]
#: Points per frame: anything numpy reads as an array of shape (frames, points, 2).
PointsInput = npt.ArrayLike
#: A parameter value: what JSON holds.
Param = Union[None, bool, int, float, str, list, tuple, dict]

class WakeyError(ValueError):
    """Wakey refused the input: a bad GIF, font, parameter or key points, or a limit exceeded."""

class ParameterError(WakeyError):
    """A keyword argument the parameter schema refused (unknown name, wrong type, out of range)."""

    #: The parameter's name as the schema spells it (``alpha``), or as given when unknown.
    name: str
    #: The value as given (empty for an unknown name).
    value: str
    #: What the parameter takes, e.g. "a number from 0 to 10000, or 0 (off)".
    expected: str

class Animation:
    """The text's control points on every frame, the key points that moved them, and the
    settings; ready to encode, edit and encode again."""

    @property
    def keypoints(self) -> npt.NDArray[np.float64]:
        """Key points per frame, shape (frames, N, 2), in GIF pixels."""
    @property
    def points(self) -> npt.NDArray[np.float64]:
        """Every glyph control point on every frame, shape (frames, M, 2), in pixels, y down."""
    @property
    def rest(self) -> npt.NDArray[np.float64]:
        """The control points of the text at rest, shape (M, 2)."""
    @property
    def glyphs(self) -> npt.NDArray[np.uint32]:
        """The glyph each control point belongs to, shape (M,)."""
    @property
    def delays_ms(self) -> npt.NDArray[np.uint32]:
        """Each frame's delay in milliseconds, shape (frames,)."""
    @property
    def frame_count(self) -> int: ...
    @property
    def text(self) -> str: ...
    @property
    def size(self) -> tuple[int, int]:
        """The canvas every frame shares, (width, height) in pixels."""
    def with_points(self, points: PointsInput) -> "Animation":
        """The same animation with every control point moved to ``points`` (the shape of
        ``points``); the moves are kept as hand edits in the project file."""
    def with_keypoints(self, keypoints: PointsInput, gif: Optional[GifInput] = None) -> "Animation":
        """Deformed again with the key points moved to ``keypoints`` (the shape of
        ``keypoints``); text, settings and font are kept. ``gif`` is needed only for an
        animation reopened with ``from_json`` without its GIF."""
    def encode(self, format: Optional[str] = None, **output: Param) -> bytes:
        """The encoded animation: gif (default), svg, svg-css, lottie, dotlottie, tgs, apng,
        webp, png (contact sheet), json (project), frames, sprites; mp4 and webm need ffmpeg.
        Keyword arguments are the schema's output parameters (speed, loop, fps, trim,
        ping_pong, gif_palette, dither, matte, quality, crf, interpolate, compose,
        compose_gap, preset), on top of those given to ``run``."""
    def save(self, path: Union[str, "os.PathLike[str]"], format: Optional[str] = None, **output: Param) -> None:
        """Writes the animation, in the format the file's extension names unless given;
        keyword arguments as for ``encode``."""
    def render_frame(self, i: int) -> npt.NDArray[np.uint8]:
        """Frame ``i`` as straight RGBA, shape (height, width, 4)."""
    def to_json(self) -> str:
        """The project file (what ``wakey animate -o x.json`` writes)."""
    @staticmethod
    def from_json(json: str, gif: Optional[GifInput] = None) -> "Animation":
        """Reopens a project file; with the GIF that drove it, key points can be edited again."""

def run(
    gif: GifInput,
    text: str,
    *,
    font: Optional[FontInput] = None,
    tracks: Optional[PointsInput] = None,
    **params: Param,
) -> Animation:
    # params: the schema's parameters by name (``wakey.schema()``); a bad one raises
    # ParameterError.
    """Tracks key points on ``gif`` (or takes ``tracks``, shape (frames, N, 2) in GIF
    pixels), aligns the glyphs of ``text`` to them and optimises their shape."""

def animate(
    gif: GifInput,
    text: str,
    output: Union[None, str, "os.PathLike[str]"] = None,
    *,
    format: Optional[str] = None,
    font: Optional[FontInput] = None,
    tracks: Optional[PointsInput] = None,
    **params: Param,
) -> Optional[bytes]:
    """``run``, then the encoded animation: written to ``output`` (format from its
    extension unless given) returning None, or returned as bytes (GIF by default)."""

def track(gif: GifInput, **params: Param) -> npt.NDArray[np.float64]:
    """The built-in tracker's key points, shape (frames, N, 2), in GIF pixels
    (``keypoints``, ``keypoint_rim`` and ``gif_background`` matter)."""

def sample_gif() -> bytes:
    """The bundled sample character (drawn by code) as GIF bytes."""

def parameters() -> dict[str, Any]:
    """Every keyword argument of ``run`` and ``animate`` with its default: ``text``,
    ``font`` and the parameter schema's entries."""

def schema() -> list[dict[str, Any]]:
    """The parameter schema: per parameter its name, type, default, range (min, max or
    choices), "off" value and help line (as the server's ``GET /api/params`` lists)."""

def fonts() -> list[str]:
    """The bundled fonts' short names, default first."""

def font_license(name: str) -> str:
    """The licence text (SIL Open Font License 1.1) of a bundled font."""

def formats() -> list[str]:
    """The output format names."""
