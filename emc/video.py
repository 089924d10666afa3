"""Videos of a run that people can share: `open_video(path, frame_size, fps)` chooses the
writer by the file's suffix.

- `.mp4`: H.264 (yuv420p, which every browser plays) through PyAV, whose wheels carry the
  encoder (`pip install -e ".[video]"`). Without PyAV it falls back to OpenCV's MPEG-4 Part 2
  (`mp4v`), which browsers do not play, and says so on stderr.
- `.gif`: a small animated GIF (Pillow; frames scaled down to GIF_MAX_WIDTH, an adaptive
  palette per frame), for a README or an issue.

Any other suffix is a ValueError naming the ones known (the entry points check it before
anything runs: `check_video_path`). Frames are BGR uint8 arrays of the size given.
"""
from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

SUFFIXES = (".mp4", ".gif")
GIF_MAX_WIDTH = 640        # px: a GIF is for a glance, not for detail
GIF_MAX_FPS = 10.0         # frames/s at most in a GIF (more only makes it big)
GIF_COLOURS = 128          # palette size per GIF frame
H264_CRF = "23"            # x264's default quality


def check_video_path(path: str | Path) -> Path:
    """The path, if its suffix is one we write and its folder exists; else ValueError."""
    p = Path(path)
    if p.suffix.lower() not in SUFFIXES:
        raise ValueError(f"--record {p}: a video is written as {' or '.join(SUFFIXES)} "
                         f"(H.264 MP4 or animated GIF), not {p.suffix or 'a file without a suffix'}")
    if not p.parent.is_dir():
        raise ValueError(f"--record {p}: directory {p.parent} does not exist")
    return p


class _Writer:
    """One video file, one frame per `write`; frame_size is (width, height)."""

    def __init__(self, path: Path, frame_size: tuple[int, int], fps: float):
        self.path = path
        self.frame_size = (int(frame_size[0]), int(frame_size[1]))
        self.fps = float(fps)
        self.frames = 0
        self.codec = ""

    def write(self, frame: np.ndarray) -> None:
        if frame.shape != (self.frame_size[1], self.frame_size[0], 3) or frame.dtype != np.uint8:
            raise ValueError(f"{self.path}: frame {frame.shape} {frame.dtype} does not match "
                             f"the video's {self.frame_size[0]}x{self.frame_size[1]} BGR uint8")
        self._write(frame)
        self.frames += 1

    def _write(self, frame: np.ndarray) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class H264Writer(_Writer):
    """H.264 in an MP4 through PyAV (libx264); width and height are made even, as yuv420p needs."""

    def __init__(self, path: Path, frame_size: tuple[int, int], fps: float):
        import av
        super().__init__(path, frame_size, fps)
        self._container = av.open(str(path), mode="w")
        self._stream = self._container.add_stream("libx264", rate=max(1, round(fps)), options={"crf": H264_CRF})
        self._stream.width = self.frame_size[0] - self.frame_size[0] % 2
        self._stream.height = self.frame_size[1] - self.frame_size[1] % 2
        self._stream.pix_fmt = "yuv420p"
        self._av = av
        self.codec = "H.264"

    def _write(self, frame: np.ndarray) -> None:
        even = frame[: self._stream.height, : self._stream.width]
        for packet in self._stream.encode(self._av.VideoFrame.from_ndarray(np.ascontiguousarray(even), format="bgr24")):
            self._container.mux(packet)

    def close(self) -> None:
        if self._container is not None:
            for packet in self._stream.encode():   # flush the encoder's delayed frames
                self._container.mux(packet)
            self._container.close()
            self._container = None


class Mp4vWriter(_Writer):
    """OpenCV's MPEG-4 Part 2: the fallback when PyAV is not installed (browsers do not play it)."""

    def __init__(self, path: Path, frame_size: tuple[int, int], fps: float):
        super().__init__(path, frame_size, fps)
        self._writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, self.frame_size)
        if not self._writer.isOpened():
            raise ValueError(f"cannot open a video writer for {path} (size {self.frame_size}, fps {fps})")
        self.codec = "MPEG-4 Part 2 (mp4v)"

    def _write(self, frame: np.ndarray) -> None:
        self._writer.write(frame)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None


class GifWriter(_Writer):
    """An animated GIF (Pillow), scaled down to GIF_MAX_WIDTH, at most GIF_MAX_FPS (frames are
    dropped evenly to get there), looping."""

    def __init__(self, path: Path, frame_size: tuple[int, int], fps: float):
        from PIL import Image
        super().__init__(path, frame_size, fps)
        self._image = Image
        self._keep_every = max(1, int(np.ceil(self.fps / GIF_MAX_FPS)))
        scale = min(1.0, GIF_MAX_WIDTH / self.frame_size[0])
        self._size = (max(1, round(self.frame_size[0] * scale)), max(1, round(self.frame_size[1] * scale)))
        self._frames: list = []
        self.codec = "GIF"

    def _write(self, frame: np.ndarray) -> None:
        if self.frames % self._keep_every:
            return
        small = cv2.resize(frame, self._size, interpolation=cv2.INTER_AREA)
        rgb = cv2.cvtColor(small, cv2.COLOR_BGR2RGB)
        self._frames.append(self._image.fromarray(rgb).quantize(colors=GIF_COLOURS))

    def close(self) -> None:
        if self._frames:
            duration_ms = round(1000.0 * self._keep_every / self.fps)
            self._frames[0].save(str(self.path), save_all=True, append_images=self._frames[1:],
                                 duration=duration_ms, loop=0, optimize=True)
            self._frames = []


def open_video(path: str | Path, frame_size: tuple[int, int], fps: float) -> _Writer:
    """The writer for `path` by its suffix (check_video_path's rules)."""
    p = check_video_path(path)
    if p.suffix.lower() == ".gif":
        try:
            return GifWriter(p, frame_size, fps)
        except ImportError:
            raise ValueError(f"--record {p}: a GIF needs Pillow: pip install -e \".[video]\"") from None
    try:
        return H264Writer(p, frame_size, fps)
    except ImportError:
        print(f"video: PyAV is not installed (pip install -e \".[video]\"), so {p} is written as "
              "MPEG-4 Part 2 (mp4v), which browsers do not play", file=sys.stderr)
        return Mp4vWriter(p, frame_size, fps)
