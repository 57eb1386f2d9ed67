"""Frame sources: every path (raw AVI packets, MJPG through OpenCV threads, FFmpeg decode,
tifffile, OpenCV files in a pool) gives the frames that were written, in order."""

import os
import threading

import av
import cv2
import numpy as np
import pytest

from leaf_tracking.errors import TrackingError
from leaf_tracking.sources import FolderSource, VideoSource, open_source, ordered_map


def frames8(n=6, h=48, w=64):
    rng = np.random.default_rng(3)
    return [rng.integers(0, 256, (h, w), dtype=np.uint8) for _ in range(n)]


def write_cv2(path, fourcc, frames, colour=False):
    h, w = frames[0].shape[:2]
    wr = cv2.VideoWriter(
        str(path), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), 30, (w, h), isColor=colour
    )
    assert wr.isOpened()
    for f in frames:
        wr.write(f)
    wr.release()


def write_av(path, codec, pix_fmt, frames, fmt):
    with av.open(str(path), "w") as c:
        s = c.add_stream(codec, rate=900)
        s.height, s.width = frames[0].shape[:2]
        s.pix_fmt = pix_fmt
        for f in frames:
            for p in s.encode(av.VideoFrame.from_ndarray(f, format=fmt)):
                c.mux(p)
        for p in s.encode():
            c.mux(p)


def test_raw_mono_avi_frames_are_exact_views_of_the_packets(tmp_path):
    fr = frames8()
    write_cv2(tmp_path / "raw.avi", "Y800", fr)
    src = open_source(tmp_path / "raw.avi", mono=True)
    assert (src.codec, src.codec_tag, len(src), src.container_fps) == ("rawvideo", "Y800", 6, 30)
    got = list(src)
    assert [g.index for g in got] == list(range(6)) and all(g.counter is None for g in got)
    for g, f in zip(got, fr):
        assert g.image.dtype == np.uint8 and np.array_equal(g.image, f)


def test_truncated_raw_avi_delivers_the_whole_frames_then_says_so(tmp_path):
    fr = frames8()
    write_cv2(tmp_path / "raw.avi", "Y800", fr)
    data = (tmp_path / "raw.avi").read_bytes()
    cut = data.rfind(fr[-2].tobytes()) + 100  # inside the fifth frame: the rest is lost
    (tmp_path / "cut.avi").write_bytes(data[:cut])
    got = []
    with pytest.raises(TrackingError, match="frame 4 holds .* bytes, not 64x48"):
        for g in open_source(tmp_path / "cut.avi"):
            got.append(g.image)
    assert len(got) == 4 and all(np.array_equal(a, b) for a, b in zip(got, fr))


def test_mjpg_gray_scene_is_mono_and_colour_stays_bgr(tmp_path):
    gray = [np.full((48, 64), v, np.uint8) for v in (40, 120, 200)]
    write_cv2(tmp_path / "g.avi", "MJPG", gray)
    for mono in (False, True):
        got = [g.image for g in open_source(tmp_path / "g.avi", mono=mono)]
        assert [a.shape for a in got] == [(48, 64)] * 3
        assert [int(np.median(a)) for a in got] == pytest.approx([40, 120, 200], abs=2)
    colour = [np.zeros((48, 64, 3), np.uint8) for _ in range(3)]
    for c in colour:
        c[..., 2] = 200  # red in BGR
    write_cv2(tmp_path / "c.avi", "MJPG", colour, colour=True)
    bgr = [g.image for g in open_source(tmp_path / "c.avi")]
    assert bgr[0].shape == (48, 64, 3)
    assert np.median(bgr[0][..., 2]) > 150 and np.median(bgr[0][..., 0]) < 50
    mono = [g.image for g in open_source(tmp_path / "c.avi", mono=True)]
    assert mono[0].shape == (48, 64) and 40 < np.median(mono[0]) < 80  # luma of that red


def test_ffmpeg_decoded_codecs_keep_depth_and_channel_order(tmp_path):
    deep = [np.full((48, 64), 1000 * k + 7, np.uint16) for k in range(4)]
    write_av(tmp_path / "d.mkv", "ffv1", "gray16le", deep, "gray16le")
    got = [g.image for g in open_source(tmp_path / "d.mkv", mono=True)]
    assert len(got) == 4 and got[0].dtype == np.uint16
    assert all(np.array_equal(a, b) for a, b in zip(got, deep))
    red = np.zeros((48, 64, 3), np.uint8)
    red[..., 2] = 200
    write_av(tmp_path / "c.avi", "rawvideo", "bgr24", [red] * 3, "bgr24")
    src = open_source(tmp_path / "c.avi")
    assert src.codec_tag not in ("Y800", "GREY")  # the FFmpeg path, not the packet one
    assert np.array_equal(next(iter(src)).image, red)


def test_not_a_video_and_no_video_stream(tmp_path):
    (tmp_path / "notes.avi").write_text("not a video")
    with pytest.raises(TrackingError, match="cannot open it"):
        VideoSource(tmp_path / "notes.avi")
    with pytest.raises(TrackingError, match="no such file"):
        VideoSource(tmp_path / "missing.avi")


@pytest.mark.parametrize(
    "ext,params,dtype",
    [
        ("tif", [cv2.IMWRITE_TIFF_COMPRESSION, 1], np.uint8),  # tifffile
        ("tif", [cv2.IMWRITE_TIFF_COMPRESSION, 1], np.uint16),
        ("tif", [], np.uint8),  # LZW: OpenCV
        ("png", [], np.uint16),  # OpenCV in a pool
        ("pgm", [], np.uint8),
    ],
)
def test_folders_give_every_file_exactly_in_numeric_order(tmp_path, ext, params, dtype):
    rng = np.random.default_rng(5)
    hi = 256 if dtype == np.uint8 else 4096
    fr = [rng.integers(0, hi, (40, 50)).astype(dtype) for _ in range(12)]
    for k, f in enumerate(fr):
        if k != 7:  # frame 7 was dropped by the camera
            cv2.imwrite(str(tmp_path / f"cam_{k}.{ext}"), f, params)
    src = FolderSource(tmp_path)
    plain = ext == "pgm" or bool(params)  # read in one thread; decoders in a pool
    assert src.workers == (1 if plain else max(1, min(4, os.cpu_count() or 1)))
    got = list(src)
    assert [g.counter for g in got] == [k for k in range(12) if k != 7]
    for g in got:
        assert g.image.dtype == dtype and np.array_equal(g.image, fr[g.counter])


def test_colour_tiff_is_bgr_and_a_broken_file_is_named(tmp_path):
    img = np.zeros((20, 30, 3), np.uint8)
    img[..., 2] = 200
    cv2.imwrite(str(tmp_path / "f_0.tif"), img, [cv2.IMWRITE_TIFF_COMPRESSION, 1])
    (tmp_path / "f_1.tif").write_bytes(b"II*\x00garbage")
    it = iter(FolderSource(tmp_path))
    assert np.array_equal(next(it).image, img)
    with pytest.raises(TrackingError, match="f_1.tif: OpenCV cannot decode it"):
        next(it)


def test_ordered_map_keeps_order_raises_at_the_item_and_stops_early():
    def slow_square(k):
        threading.Event().wait(0.001 * (k % 3))
        return k * k

    assert list(ordered_map(slow_square, range(40), 3, depth=4)) == [k * k for k in range(40)]
    assert list(ordered_map(slow_square, range(5), 1)) == [0, 1, 4, 9, 16]

    def fail_at_5(k):
        if k == 5:
            raise TrackingError("item 5")
        return k

    got = []
    with pytest.raises(TrackingError, match="item 5"):
        for v in ordered_map(fail_at_5, range(20), 2, depth=3):
            got.append(v)
    assert got == [0, 1, 2, 3, 4]
    it = ordered_map(slow_square, range(10_000), 2, depth=4)
    assert [next(it) for _ in range(3)] == [0, 1, 4]
    it.close()  # leaving early shuts the pool down, no thread stays behind
    assert not any(t.name.startswith("frame-read") for t in threading.enumerate())
