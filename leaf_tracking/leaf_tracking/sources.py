"""Frame sources: video files (what FFmpeg decodes, through PyAV) and folders of numbered image
files (TIFF/PNG/BMP/PGM/JPEG, 8 or 16 bit, mono or colour, as high-speed cameras export).

Speed matters here more than anywhere else in the package: the tracker handles 2000-3000 frames/s,
so the source bounds `track` end to end. Hence:
- videos go through PyAV, not cv2.VideoCapture: FFmpeg's own threads decode compressed codecs in
  parallel, and mono recordings (raw Y800/GREY AVI, FFV1/PNG gray or gray16) come out as mono
  arrays without the BGR round trip OpenCV forces (raw 1280x1024 AVI: ~400 fps through
  VideoCapture, several thousand through PyAV). 16-bit mono stays 16 bit;
- uncompressed TIFFs (what camera software exports) are read with tifffile, ~4x faster than
  OpenCV's libtiff path; compressed ones, and every other format, with cv2.imread, several
  files at a time in a thread pool (the decoders release the GIL).
A container's fps is reported but never trusted as the true rate: high-speed recordings are
often stored at 25/30 fps; the true rate is a parameter of the CLI and the nodes.
"""

from __future__ import annotations

import os
import queue
import re
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import av
import cv2
import numpy as np
import tifffile

from .errors import TrackingError

IMAGE_SUFFIXES = (".tif", ".tiff", ".png", ".bmp", ".jpg", ".jpeg", ".pgm")
_DIGITS = re.compile(r"(\d+)(?!.*\d)")
_MONO = ("gray", "gray8", "gray16le", "gray16be")  # PyAV returns these as 2-D arrays as they are
_RAW_MONO_TAGS = ("Y800", "GREY", "Y8  ")  # FourCCs of top-down 8-bit mono raw frames


def _workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


@dataclass
class SourceFrame:
    index: int  # position in the source, from 0
    counter: int | None  # the camera's frame number where the source has one
    image: np.ndarray  # as decoded: 2-D mono (8/16 bit) or BGR


def ordered_map(fn: Callable, items: Iterable, workers: int, depth: int = 8) -> Iterator:
    """fn over items in a pool of threads, results in input order, at most `depth` in flight
    (memory stays flat on a 10 000-frame folder). An exception of fn is raised at its item."""
    if workers <= 1:
        yield from map(fn, items)
        return
    with ThreadPoolExecutor(workers, thread_name_prefix="frame-read") as ex:
        pending: deque = deque()
        try:
            for it in items:
                pending.append(ex.submit(fn, it))
                if len(pending) >= depth:
                    yield pending.popleft().result()
            while pending:
                yield pending.popleft().result()
        finally:
            for f in pending:
                f.cancel()


def _read_cv2(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise TrackingError(f"image {path}: OpenCV cannot decode it")
    return img


def _read_tiff(path: Path) -> np.ndarray:
    """Uncompressed mono TIFF through tifffile; anything else (compressed, colour - tifffile
    gives RGB where the package's convention is BGR) through OpenCV."""
    try:
        with tifffile.TiffFile(path) as tf:
            page = tf.pages[0]
            if page.compression == 1 and page.samplesperpixel == 1:
                return page.asarray()
    except (tifffile.TiffFileError, ValueError, OSError, IndexError):
        pass  # OpenCV decides, and names the file if it cannot read it either
    return _read_cv2(path)


def _plain(path: Path) -> bool:
    """Stored without compression: BMP, PGM, or a TIFF whose first page is uncompressed."""
    suffix = path.suffix.lower()
    if suffix in (".bmp", ".pgm"):
        return True
    if suffix not in (".tif", ".tiff"):
        return False
    try:
        with tifffile.TiffFile(path) as tf:
            return tf.pages[0].compression == 1
    except (tifffile.TiffFileError, ValueError, OSError, IndexError):
        return False


class FolderSource:
    """Numbered image files in one folder, in numeric order of the last digit group of the
    name (frame_9.tif before frame_10.tif); that number is the frame counter, so missing files
    are reported as dropped frames."""

    def __init__(self, folder: str | Path, workers: int | None = None) -> None:
        self.path = Path(folder)
        files = [p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
        if not files:
            raise TrackingError(
                f"image folder {self.path}: no files ending in {', '.join(IMAGE_SUFFIXES)}"
            )
        nums = [_DIGITS.search(p.stem) for p in files]
        if all(nums):
            order = sorted(zip((int(m.group(1)) for m in nums), files))
            counters = [c for c, _ in order]
            if len(set(counters)) != len(counters):
                raise TrackingError(
                    f"image folder {self.path}: two files carry the same frame "
                    "number; keep one sequence per folder"
                )
            self.files = [f for _, f in order]
            self.counters: list[int | None] = list(counters)
        else:
            self.files = sorted(files)
            self.counters = [None] * len(files)
        self.container_fps = None
        # Decoders (PNG, JPEG, compressed TIFF) run in parallel; plain reads (uncompressed TIFF,
        # BMP, PGM) are mostly Python and file calls, slower in threads (the GIL) than in one.
        self.workers = (
            workers if workers is not None else (1 if _plain(self.files[0]) else _workers())
        )

    def __len__(self) -> int:
        return len(self.files)

    def __iter__(self) -> Iterator[SourceFrame]:
        def read(f: Path) -> np.ndarray:
            return _read_tiff(f) if f.suffix.lower() in (".tif", ".tiff") else _read_cv2(f)

        images = ordered_map(read, self.files, self.workers)
        for i, (img, c) in enumerate(zip(images, self.counters)):
            yield SourceFrame(i, c, img)


class VideoSource:
    """A video file through PyAV. Mono pixel formats come out 2-D (8 or 16 bit); colour ones as
    BGR, or as 8-bit mono when the consumer only tracks (mono=True: FFmpeg converts, which costs
    less than a BGR frame and a conversion of our own). A colour-coded recording of a gray scene
    (MJPG from a mono writer: three equal planes) is collapsed to mono either way."""

    def __init__(self, path: str | Path, mono: bool = False) -> None:
        self.path = Path(path)
        self.mono = mono
        if not self.path.is_file():
            raise TrackingError(f"video {self.path}: no such file")
        try:
            with av.open(str(self.path)) as c:
                if not c.streams.video:
                    raise TrackingError(f"video {self.path}: the file has no video stream")
                s = c.streams.video[0]
                self._n = int(s.frames or 0)
                rate = s.average_rate or s.guessed_rate
                self.container_fps = float(rate) if rate else None
                self.codec = s.codec_context.name
                self.pix_fmt = s.codec_context.pix_fmt
                self.codec_tag = s.codec_context.codec_tag
                self.width, self.height = s.width, s.height
        except av.FFmpegError as e:
            raise TrackingError(
                f"video {self.path}: cannot open it ({e}); export an image "
                "folder (TIFF/PNG) or an AVI/MKV instead"
            ) from None

    def __len__(self) -> int:
        return max(self._n, 0)

    def __iter__(self) -> Iterator[SourceFrame]:
        if self.codec == "rawvideo" and self.codec_tag in _RAW_MONO_TAGS:
            yield from self._raw_packets()
            return
        if self.codec == "mjpeg":
            flag = self._jpeg_flag()
            if flag is not None:
                yield from self._jpeg_packets(flag)
                return
        with av.open(str(self.path)) as c:
            s = c.streams.video[0]
            s.thread_type = "AUTO"  # frame + slice threads: compressed codecs decode in parallel
            i = 0
            frames = c.decode(s)
            while True:
                try:
                    fr = next(frames)
                except StopIteration:
                    return
                except av.FFmpegError as e:
                    raise TrackingError(
                        f"video {self.path}: frame {i} cannot be decoded ({e}); "
                        f"the frames before it were delivered"
                    ) from None
                yield SourceFrame(i, None, self._array(fr))
                i += 1

    def _raw_packets(self) -> Iterator[SourceFrame]:
        """Uncompressed top-down 8-bit mono: each packet is the frame, used in place (a view on
        the packet's buffer), without a decoder pass and its copy - half the cost per frame."""
        h, w = self.height, self.width
        for i, buf in enumerate(self._packets()):
            if buf.size != w * h:
                raise TrackingError(
                    f"video {self.path}: frame {i} holds {buf.size} bytes, "
                    f"not {w}x{h}; the file is truncated or not raw mono"
                )
            yield SourceFrame(i, None, buf.reshape(h, w))

    def _packets(self) -> Iterator[np.ndarray]:
        with av.open(str(self.path)) as c, _ReadAhead(self.path) as ahead:
            for pkt in c.demux(c.streams.video[0]):
                if pkt.size:  # the last packet is an empty flush marker
                    ahead.consumed(pkt.size)
                    yield np.frombuffer(pkt, np.uint8)

    def _jpeg_flag(self) -> int | None:
        """How to decode MJPG with OpenCV: gray (libjpeg-turbo skips the chroma) when only
        tracking or when the first frame is a gray scene, else colour. None when OpenCV cannot
        decode the first frame (MJPG without Huffman tables...): FFmpeg decodes it then."""
        first = next(iter(self._packets()), None)
        img = None if first is None else cv2.imdecode(first, cv2.IMREAD_COLOR)
        if img is None:
            return None
        return cv2.IMREAD_GRAYSCALE if self.mono or _is_gray_bgr(img) else cv2.IMREAD_COLOR

    def _jpeg_packets(self, flag: int) -> Iterator[SourceFrame]:
        """MJPG: FFmpeg only demuxes, OpenCV decodes several frames at a time in threads
        (FFmpeg's mjpeg decoder runs one frame at a time: 1280x1024 ~250 fps vs ~550)."""

        def decode(buf: np.ndarray) -> np.ndarray | None:
            return cv2.imdecode(buf, flag)

        for i, img in enumerate(ordered_map(decode, self._packets(), _workers(), 16)):
            if img is None:
                raise TrackingError(
                    f"video {self.path}: frame {i} (JPEG) cannot be decoded; "
                    "the frames before it were delivered"
                )
            yield SourceFrame(i, None, img)

    def _array(self, fr: av.VideoFrame) -> np.ndarray:
        name = fr.format.name
        if name in _MONO:
            img = fr.to_ndarray()
            return img if img.dtype.isnative else img.astype(img.dtype.newbyteorder("="))
        if self.mono or _is_gray_yuv(fr):
            return fr.to_ndarray(format="gray16le" if _deep(fr) else "gray")
        img = fr.to_ndarray(format="bgr24")
        return cv2.extractChannel(img, 0) if _is_gray_bgr(img) else img


class _ReadAhead:
    """Asks the kernel to read the next window of the file while the current one is used
    (posix_fadvise WILLNEED): FFmpeg reads 32 kB at a time, and from a cold page cache a raw
    1280x1024 recording then came at ~680 fps; with the window ahead, ~1150 fps here."""

    WINDOW = 256 << 20

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_RDONLY) if hasattr(os, "posix_fadvise") else None
        self._pos = 0
        self._advised = 0

    def consumed(self, nbytes: int) -> None:
        self._pos += nbytes
        if self._fd is not None and self._pos + self.WINDOW // 2 > self._advised:
            os.posix_fadvise(self._fd, self._advised, self.WINDOW, os.POSIX_FADV_WILLNEED)
            self._advised += self.WINDOW

    def __enter__(self) -> _ReadAhead:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.close(self._fd)


def _deep(fr: av.VideoFrame) -> bool:
    """More than 8 bits per component (gray10/12, yuv420p10 ...): keep 16 bit when tracking."""
    return any(c.bits > 8 for c in fr.format.components)


def _is_gray_yuv(fr: av.VideoFrame) -> bool:
    """A grayscale scene coded as 8-bit YUV (MJPG from a mono writer) has flat chroma at 128;
    checked on a sparse sample of both chroma planes."""
    if not fr.format.name.startswith("yuv") or len(fr.planes) < 3 or _deep(fr):
        return False
    for plane in fr.planes[1:3]:
        c = np.frombuffer(plane, np.uint8)[::61]
        if c.size == 0 or int(c.min()) < 127 or int(c.max()) > 129:
            return False
    return True


def _is_gray_bgr(img: np.ndarray) -> bool:
    """A grayscale video decoded to BGR has three equal planes; checked on a sparse grid only
    (the full comparison would cost as much as the tracking)."""
    s = img[::16, ::16]
    return bool(np.array_equal(s[:, :, 0], s[:, :, 1]) and np.array_equal(s[:, :, 0], s[:, :, 2]))


def open_source(path: str | Path, mono: bool = False) -> FolderSource | VideoSource:
    """A folder or a video. mono=True: the consumer only tracks, colour videos may come out as
    8/16-bit mono (image folders are returned as stored either way)."""
    p = Path(path)
    if p.is_dir():
        return FolderSource(p)
    if p.is_file():
        return VideoSource(p, mono)
    raise TrackingError(f"source {p}: neither a video file nor an image folder")


def prefetch(
    frames: Iterator[SourceFrame] | FolderSource | VideoSource, depth: int = 16
) -> Iterator[SourceFrame]:
    """Decode in a background thread while the caller tracks: the decoders (FFmpeg, OpenCV,
    file reads) release the GIL, so on 2 cores decoding and tracking overlap. Errors of the
    decoder are re-raised in the caller; leaving the loop early stops the thread."""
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
