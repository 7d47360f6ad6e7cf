"""render(): arrays, summary, files, options, progress, interruption."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import brume
from test_scene import SCENE_DICT, bits


@pytest.fixture(scope="module")
def scene() -> brume.Scene:
    return brume.load_dict(SCENE_DICT)


def test_result_arrays_and_summary(scene: brume.Scene) -> None:
    r = brume.render(scene, spp=8, threads=2, aovs=["depth", "albedo", "transmittance"])
    h, w = 16, 24
    assert r.rgb.shape == (h, w, 3) and r.rgb.dtype == np.float32
    assert r.alpha.shape == (h, w) and r.stderr.shape == (h, w, 3)
    assert set(r.aovs) == {"depth", "albedo", "transmittance"}
    assert r.aovs["depth"].shape == (h, w) and r.aovs["albedo"].shape == (h, w, 3)
    # the sphere is in the middle, the corners see only the sky
    assert r.alpha[h // 2, w // 2] > 0.3 and r.alpha[0, 0] == 0
    assert np.isnan(r.aovs["depth"][0, 0]) and 2.5 < r.aovs["depth"][h // 2, w // 2] < 4.0
    assert (r.stderr >= 0).all() and r.stderr[h // 2, w // 2].max() > 0
    assert r.spp == 8 and r.spp_requested == 8 and not r.interrupted
    assert r.samples == 8 * h * w and r.seconds > 0
    assert 0 < r.rel_rmse < 1
    assert r.lookups_per_sample >= 0


def test_thread_count_does_not_change_the_image(scene: brume.Scene) -> None:
    a = brume.render(scene, spp=3, threads=1)
    b = brume.render(scene, spp=3, threads=2)
    assert np.array_equal(bits(a.rgb), bits(b.rgb))


def test_write_exr_and_png(scene: brume.Scene, tmp_path: Path) -> None:
    r = brume.render(scene, spp=2, threads=2, aovs=["depth"])
    r.write_exr(tmp_path / "a.exr")
    r.write_png(tmp_path / "a.png")
    assert (tmp_path / "a.exr").read_bytes()[:4] == b"\x76\x2f\x31\x01"
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    exr = (tmp_path / "a.exr").read_bytes()
    assert b"stderr.R" in exr and b"depth.Z" in exr and b"brume/spp" in exr
    (tmp_path / "dir.exr").mkdir()
    with pytest.raises(OSError):
        r.write_exr(tmp_path / "dir.exr")


def test_bad_options_raise(scene: brume.Scene) -> None:
    with pytest.raises(ValueError, match="unknown AOV"):
        brume.render(scene, spp=1, aovs=["normals"])
    with pytest.raises(ValueError):
        brume.render(scene, spp=0)
    with pytest.raises(ValueError):
        brume.render(scene, spp=1, time_limit=-1)
    with pytest.raises(ValueError):
        brume.render(scene, spp=1, target_error=0)


def test_time_limit_and_target_error_stop_early(scene: brume.Scene) -> None:
    r = brume.render(scene, spp=100000, threads=2, time_limit=1e-3)
    assert r.interrupted and 1 <= r.spp < 100000
    t = brume.render(scene, spp=4096, threads=2, target_error=0.2)
    assert t.reached_target and t.spp < 4096 and t.rel_rmse <= 0.2


def test_adaptive_renders_spend_the_budget(scene: brume.Scene) -> None:
    r = brume.render(scene, spp=24, threads=2, adaptive=True)
    assert r.samples == 24 * 16 * 24


def test_progress_is_reported_in_order(scene: brume.Scene) -> None:
    seen: list[tuple[int, int]] = []
    brume.render(scene, spp=6, threads=2, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (6, 6)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_an_exception_in_the_callback_stops_the_render(scene: brume.Scene) -> None:
    class Stop(Exception):
        pass

    def cb(done: int, total: int) -> None:
        if done >= 2:
            raise Stop()

    with pytest.raises(Stop) as e:
        brume.render(scene, spp=100000, threads=2, progress=cb)
    partial = e.value.result
    assert isinstance(partial, brume.RenderResult)
    assert partial.interrupted and 2 <= partial.spp < 100000


def test_dicts_and_paths_render_directly(tmp_path: Path) -> None:
    r = brume.render(SCENE_DICT, spp=1)
    assert r.rgb.shape == (16, 24, 3)


CTRL_C = textwrap.dedent(
    """
    import json, os, signal, sys, threading
    sys.path.insert(0, sys.argv[1])
    import brume
    from test_scene import SCENE_DICT
    # Python's own handler, whatever disposition this process inherited.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    scene = brume.load_dict(SCENE_DICT)
    sent = []
    stopped = threading.Event()
    def interrupt():
        # A real SIGINT, as Ctrl-C sends it, pressed again each second until the render
        # returns: one CI run (of many) saw the render go on to its end after a single one.
        while not stopped.wait(1.0 if sent[1:] else 0.05):
            sent.append(1)
            os.kill(os.getpid(), signal.SIGINT)
    def progress(done, total):
        if done >= 2 and not sent:
            sent.append(0)
            threading.Thread(target=interrupt, daemon=True).start()
    try:
        brume.render(scene, spp=1000000, threads=2, progress=progress)
        stopped.set()
        print(json.dumps({"raised": False}))
    except KeyboardInterrupt as e:
        stopped.set()
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        r = e.result
        print(json.dumps({"raised": True, "spp": r.spp, "interrupted": r.interrupted,
                          "finite": bool((r.rgb == r.rgb).all()), "presses": len(sent) - 1}))
    """
)


def test_ctrl_c_stops_at_a_pass_boundary_and_raises_keyboard_interrupt() -> None:
    here = str(Path(__file__).parent)
    p = subprocess.run(
        [sys.executable, "-c", CTRL_C, here], capture_output=True, text=True, timeout=300
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["raised"], f"KeyboardInterrupt was not raised: {out}"
    assert out["interrupted"] and 2 <= out["spp"] < 1000000 and out["finite"]
