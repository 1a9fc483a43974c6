"""``landsight render`` radiometric-fidelity options: reflectance, solar disc, noise, optics."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.studies.cli import main

SMALL = ["--terrain", "cliff", "--terrain-size", "64", "--resolution", "24", "--spp", "2"]


def test_render_with_hapke_disc_noise_auto_exposure_and_psf(variant, tmp_path, capsys):
    import OpenEXR

    from landsight.renderers.frame import read_frame

    out = tmp_path / "out"
    # 1000 m up: the 24 px frame spans the whole 32 m cliff terrain, lit and shadowed
    rc = main(["render", *SMALL, "--altitude", "1000", "--reflectance", "hapke",
               "--regolith-preset", "mars",
               "--reflectance-param", "theta_bar_deg=20", "--sun-disc", "--sun-elevation",
               "5", "--noise", "--read-noise-e", "5", "--exposure", "auto", "--psf", "gaussian",
               "--psf-sigma-px", "0.7", "--jitter-rate-mrad-s", "2", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    with OpenEXR.File(str(out / "camera.exr"), separate_channels=True) as f:
        assert "shadow_fraction" in f.channels()
    frame = read_frame(out / "camera.exr")
    meta = frame.metadata
    assert meta["surface"]["reflectance"] == "hapke"
    assert meta["surface"]["params"]["theta_bar_deg"] == 20.0
    assert meta["surface"]["albedo"] == 0.6  # the Mars preset's w
    assert meta["sun"]["disc"] is True and meta["exposure"]["mode"] == "auto"
    assert meta["noise"]["read_noise_e"] == 5.0 and meta["optics"]["psf"] == "gaussian"
    assert meta["optics"]["jitter"]["rate_mrad_s"] == 2.0
    sf = frame.shadow_fraction[frame.valid]
    assert np.all((sf >= 0) & (sf <= 1))
    # a 5 deg sun with auto-exposure is not black
    assert np.percentile(frame.dn[frame.valid], 99) > 1000


def test_fixed_exposure_and_lambert_default(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    out = tmp_path / "o"
    assert main(["render", *SMALL, "--exposure", "0.02", "--out", str(out)]) == 0
    frame = read_frame(out / "camera.exr")
    assert frame.metadata["exposure_s"] == 0.02 and frame.shadow_fraction is None
    assert frame.metadata["surface"]["reflectance"] == "lambert"


@pytest.mark.parametrize("args, option", [
    (["--reflectance", "phong"], "--reflectance"),
    (["--reflectance", "hapke", "--reflectance-param", "theta_bar_deg=80"],
     "--reflectance-param"),
    (["--reflectance", "hapke", "--reflectance-param", "nonsense"], "--reflectance-param"),
    (["--reflectance", "lunar-lambert", "--albedo", "0.6"], "--albedo"),
    (["--regolith-preset", "venus", "--reflectance", "hapke"], "--regolith-preset"),
    (["--exposure", "soon"], "--exposure"),
    (["--exposure", "-1"], "--exposure"),
    (["--noise", "--read-noise-e", "-3"], "--read-noise-e"),
    (["--psf", "bokeh"], "--psf"),
    (["--jitter-rate-mrad-s", "-1"], "--jitter-rate-mrad-s"),
    (["--sun-distance-au", "0"], "--sun-distance-au"),
])
def test_bad_fidelity_options_exit_2_and_write_nothing(tmp_path, capsys, args, option):
    out = tmp_path / "never"
    assert main(["render", *SMALL, *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert option in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
