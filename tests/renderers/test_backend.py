"""Backend choice: a wrong libLLVM must never kill the process (exit 134)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import landsight.renderers.backend as backend
from landsight.renderers.backend import (
    MIN_LLVM_MAJOR,
    choose_variant,
    find_libllvm,
    llvm_major_from_name,
)

ROOT = Path(__file__).resolve().parents[2]
LLVM15 = Path("/usr/lib/x86_64-linux-gnu/libLLVM-15.so")
SIGABRT_EXIT = 134

RENDER_TINY = textwrap.dedent("""
    from landsight.renderers.backend import set_variant
    v = set_variant()
    import mitsuba as mi
    import numpy as np
    s = mi.load_dict({'type': 'scene', 'i': {'type': 'direct'}, 'r': {'type': 'rectangle'},
                      'e': {'type': 'constant'},
                      's': {'type': 'perspective', 'film': {'type': 'hdrfilm',
                                                            'width': 4, 'height': 4}}})
    img = np.asarray(mi.render(s, spp=1))
    print(v, float(img.mean()))
""")


def run_child(code: str, **env_changes: str | None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for k, v in env_changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)


@pytest.fixture
def automatic(monkeypatch):
    """Automatic choice (no variant or libLLVM from the environment) on a machine without
    a working NVIDIA GPU; the monkeypatch, to force the rest."""
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.delenv("LANDSIGHT_VARIANT", raising=False)
    monkeypatch.setattr(backend, "_cuda_works", lambda: False)
    return monkeypatch


def _fake_libs(folder: Path, monkeypatch, *names: str) -> list[Path]:
    """Empty files named like libLLVMs in ``folder``, the only place searched."""
    paths = [folder / name for name in names]
    for p in paths:
        p.write_bytes(b"")
    monkeypatch.setattr(backend, "_LLVM_SEARCH_GLOBS", (str(folder / "libLLVM*.so*"),))
    return paths


def _no_probe(path: str) -> bool:
    raise AssertionError(f"no probe render expected, got one of {path}")


@pytest.mark.parametrize(("name", "major"), [
    ("/usr/lib/x86_64-linux-gnu/libLLVM-15.so", 15),
    ("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", 19),
    ("/usr/lib/llvm-17/lib/libLLVM.so", 17),
    ("/opt/lib/libLLVM.so", None),
])
def test_llvm_major_from_name(name, major):
    assert llvm_major_from_name(name) == major


@pytest.mark.skipif(not LLVM15.exists(), reason=f"{LLVM15} not on this machine")
def test_forced_libllvm15_falls_back_cleanly():
    """Automatic choice with DRJIT_LIBLLVM_PATH at LLVM 15: scalar fallback that renders."""
    r = run_child(RENDER_TINY, DRJIT_LIBLLVM_PATH=str(LLVM15), LANDSIGHT_VARIANT=None)
    assert r.returncode != SIGABRT_EXIT, r.stderr[-2000:]
    assert r.returncode == 0, r.stderr[-2000:]
    variant, mean = r.stdout.split()
    assert variant == "scalar_rgb"
    assert float(mean) > 0  # it rendered
    assert "libllvm19" in r.stderr  # the one-line hint on the fast path


@pytest.mark.skipif(not LLVM15.exists(), reason=f"{LLVM15} not on this machine")
def test_forced_libllvm15_with_llvm_requested_is_a_clean_error():
    r = run_child(RENDER_TINY, DRJIT_LIBLLVM_PATH=str(LLVM15), LANDSIGHT_VARIANT="llvm_ad_rgb")
    assert r.returncode not in (0, SIGABRT_EXIT)
    assert "BackendError" in r.stderr and "libLLVM >= 16" in r.stderr


def test_unversioned_link_to_libllvm15_is_rejected(tmp_path, automatic):
    """The version comes from the link's target; no probe render is needed to refuse it."""
    (lib,) = _fake_libs(tmp_path, automatic, "libLLVM-15.so")
    link = tmp_path / "libLLVM.so"
    link.symlink_to(lib)
    automatic.setenv("DRJIT_LIBLLVM_PATH", str(link))
    automatic.setattr(backend, "probe_llvm", _no_probe)
    choice = choose_variant()
    assert choice.variant == "scalar_rgb" and choice.libllvm_path is None
    assert "is libLLVM 15" in choice.reason


@pytest.mark.skipif(not LLVM15.exists(), reason=f"{LLVM15} not on this machine")
def test_probe_of_libllvm15_survives_in_the_parent():
    """The probe renders in a child; LLVM 15 kills only the child (exit 134 there)."""
    from landsight.renderers.backend import probe_llvm

    probe_llvm.cache_clear()
    assert probe_llvm(str(LLVM15)) is False


def test_automatic_choice_takes_the_libllvm_found(automatic):
    automatic.setattr(backend, "find_libllvm", lambda: "/opt/llvm/libLLVM.so.19.1")
    choice = choose_variant()
    assert choice.variant == "llvm_ad_rgb"
    assert choice.libllvm_path == "/opt/llvm/libLLVM.so.19.1"


def test_automatic_choice_without_libllvm_is_scalar(automatic):
    automatic.setattr(backend, "find_libllvm", lambda: None)
    choice = choose_variant()
    assert choice.variant == "scalar_rgb" and choice.libllvm_path is None
    assert choice.reason == f"no libLLVM >= {MIN_LLVM_MAJOR} found"


def test_automatic_choice_prefers_a_working_gpu(automatic):
    automatic.setattr(backend, "_cuda_works", lambda: True)
    automatic.setattr(backend, "find_libllvm", lambda: "/opt/llvm/libLLVM.so.19.1")
    choice = choose_variant()
    assert choice.variant == "cuda_ad_rgb" and choice.libllvm_path is None


def test_find_libllvm_takes_the_newest_of_version_16_or_more(tmp_path, automatic):
    automatic.setattr(backend, "probe_llvm", _no_probe)
    _, _, newest = _fake_libs(tmp_path, automatic, "libLLVM-15.so", "libLLVM.so.17",
                              "libLLVM.so.19.1")
    assert find_libllvm() == str(newest)


def test_find_libllvm_refuses_an_old_one_without_probing(tmp_path, automatic):
    automatic.setattr(backend, "probe_llvm", _no_probe)
    _fake_libs(tmp_path, automatic, "libLLVM-15.so")
    assert find_libllvm() is None


@pytest.mark.parametrize("survives", [True, False])
def test_find_libllvm_probes_a_file_without_version(tmp_path, automatic, survives):
    (lib,) = _fake_libs(tmp_path, automatic, "libLLVM.so")
    probed = []
    automatic.setattr(backend, "probe_llvm", lambda p: probed.append(p) or survives)
    assert find_libllvm() == (str(lib) if survives else None)
    assert probed == [str(lib)]
