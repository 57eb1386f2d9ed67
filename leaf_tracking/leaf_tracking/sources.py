"""Frame sources: video files (anything OpenCV decodes) and folders of numbered image files
(TIFF/PNG/BMP/JPEG, 8 or 16 bit, mono or colour, as high-speed cameras export).

Videos decode to 8 bit (OpenCV converts every codec to BGR; a gray video comes back as three
equal planes and is collapsed to mono): 16-bit recordings should be exported as TIFF/PNG folders.
A container's fps is reported but never trusted as the true rate: high-speed recordings are
often stored at 25/30 fps; the true rate is a parameter of the CLI and the nodes.
"""

from __future__ import annotations

import queue
import re
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .errors import TrackingError

IMAGE_SUFFIXES = (".tif", ".tiff", ".png", ".bmp", ".jpg", ".jpeg", ".pgm")
_DIGITS = re.compile(r"(\d+)(?!.*\d)")


@dataclass
class SourceFrame:
    index: int                 # position in the source, from 0
    counter: int | None        # the camera's frame number where the source has one
    image: np.ndarray          # as decoded: 2-D mono (8/16 bit) or BGR


class FolderSource:
    """Numbered image files in one folder, in numeric order of the last digit group of the
    name (frame_9.tif before frame_10.tif); that number is the frame counter, so missing files
    are reported as dropped frames."""

    def __init__(self, folder: str | Path) -> None:
        self.path = Path(folder)
        files = [p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
        if not files:
            raise TrackingError(f"image folder {self.path}: no files ending in "
                                f"{', '.join(IMAGE_SUFFIXES)}")
        nums = [_DIGITS.search(p.stem) for p in files]
        if all(nums):
            order = sorted(zip((int(m.group(1)) for m in nums), files))
            counters = [c for c, _ in order]
            if len(set(counters)) != len(counters):
                raise TrackingError(f"image folder {self.path}: two files carry the same frame "
                                    "number; keep one sequence per folder")
            self.files = [f for _, f in order]
            self.counters: list[int | None] = list(counters)
        else:
            self.files = sorted(files)
            self.counters = [None] * len(files)
        self.container_fps = None

    def __len__(self) -> int:
        return len(self.files)

    def __iter__(self) -> Iterator[SourceFrame]:
        for i, (f, c) in enumerate(zip(self.files, self.counters)):
            img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
            if img is None:
                raise TrackingError(f"image {f}: OpenCV cannot decode it")
            yield SourceFrame(i, c, img)


class VideoSource:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise TrackingError(f"video {self.path}: no such file")
        cap = cv2.VideoCapture(str(self.path))
        ok = cap.isOpened()
        self._n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if ok else 0
        self.container_fps = float(cap.get(cv2.CAP_PROP_FPS)) if ok else None
        cap.release()
        if not ok:
            raise TrackingError(f"video {self.path}: OpenCV cannot open it (codec/container "
                                "unsupported; export an image folder or an AVI/MKV instead)")

    def __len__(self) -> int:
        return max(self._n, 0)

    def __iter__(self) -> Iterator[SourceFrame]:
        cap = cv2.VideoCapture(str(self.path))
        try:
            i = 0
            while True:
                ok, img = cap.read()
                if not ok:
                    break
                if img.ndim == 3 and img.shape[2] == 3 and _is_gray_bgr(img):
                    img = cv2.extractChannel(img, 0)  # contiguous copy, ~5x faster than numpy
                yield SourceFrame(i, None, img)
                i += 1
        finally:
            cap.release()


def _is_gray_bgr(img: np.ndarray) -> bool:
    """A grayscale video decoded to BGR has three equal planes; checked on a sparse grid only
    (the full comparison would cost as much as the tracking)."""
    s = img[::16, ::16]
    return bool(np.array_equal(s[:, :, 0], s[:, :, 1]) and np.array_equal(s[:, :, 0], s[:, :, 2]))


def open_source(path: str | Path) -> FolderSource | VideoSource:
    p = Path(path)
    if p.is_dir():
        return FolderSource(p)
    if p.is_file():
        return VideoSource(p)
    raise TrackingError(f"source {p}: neither a video file nor an image folder")


def prefetch(frames: Iterator[SourceFrame] | FolderSource | VideoSource,
             depth: int = 16) -> Iterator[SourceFrame]:
    """Decode in a background thread while the caller tracks: OpenCV's decoders release the
    GIL, so on 2 cores decoding and tracking overlap. Errors of the decoder are re-raised in the
    caller; leaving the loop early stops the thread."""
    q: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()
    end = object()

    def work() -> None:
        try:
            for fr in frames:
                while not stop.is_set():
                    try:
                        q.put(fr, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    return
            q.put(end)
        except BaseException as e:  # noqa: BLE001 - handed to the consumer
            q.put(e)

    t = threading.Thread(target=work, name="frame-prefetch", daemon=True)
    t.start()
    try:
        while True:
            item = q.get()
            if item is end:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        while t.is_alive():
            try:
                q.get_nowait()
            except queue.Empty:
                t.join(0.05)
