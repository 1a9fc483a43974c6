"""Backend choice: a wrong libLLVM must never kill the process (exit 134)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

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


@pytest.mark.skipif(not LLVM15.exists(), reason=f"{LLVM15} not on this machine")
def test_unversioned_link_to_libllvm15_is_rejected(tmp_path, monkeypatch):
    link = tmp_path / "libLLVM.so"
    link.symlink_to(LLVM15)
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(link))
    monkeypatch.delenv("LANDSIGHT_VARIANT", raising=False)
    choice = choose_variant()
    assert choice.variant in ("scalar_rgb", "cuda_ad_rgb")
    assert choice.libllvm_path is None


@pytest.mark.skipif(not LLVM15.exists(), reason=f"{LLVM15} not on this machine")
def test_probe_of_libllvm15_survives_in_the_parent():
    """The probe renders in a child; LLVM 15 kills only the child (exit 134 there)."""
    from landsight.renderers.backend import probe_llvm

    probe_llvm.cache_clear()
    assert probe_llvm(str(LLVM15)) is False


def test_automatic_choice_prefers_a_new_enough_libllvm(monkeypatch):
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.delenv("LANDSIGHT_VARIANT", raising=False)
    found = find_libllvm()
    choice = choose_variant()
    if found is None:
        assert choice.variant in ("scalar_rgb", "cuda_ad_rgb")
    else:
        assert (llvm_major_from_name(found) or MIN_LLVM_MAJOR) >= MIN_LLVM_MAJOR
        assert choice.variant in ("llvm_ad_rgb", "cuda_ad_rgb")
