"""Far and absurd numbers, sizes and ray counts refused up front (commands and studies
alike): one line on stderr, exit 2, nothing written."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest

from landsight.studies.cli import main


def _refused(capsys, argv, out, text):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0], err
    assert not out.exists() or not any(out.iterdir())


@pytest.fixture
def small_machine(monkeypatch):
    """A machine with 8 GiB free, whatever this one has."""
    import psutil

    mem = namedtuple("mem", "available")
    monkeypatch.setattr(psutil, "virtual_memory", lambda: mem(8 * 2**30))


@pytest.mark.parametrize("toml,text", [
    ("[site]\ntarget_x_m = 1e9\n", "site.target_x_m: must be in [-21000000, 21000000]"),
    # on the body, but 1e5 m off a 8 m terrain: select refuses it, so does the study
    ("[site]\ntarget_x_m = 1e5\n", "site.target_x_m: the target is"),
    ('[sweep]\n"site.target_y_m" = [0.0, 5e4]\n', "site.target_x_m: the target is"),
    ("[sun]\nirradiance_w_m2 = 1e308\n", "sun.irradiance_w_m2: must be in (0, 136100]"),
    ("[sensors.camera]\ngain_e_per_dn = 1e308\n", "sensors.camera.gain_e_per_dn"),
    ("[sensors.camera]\ngain_e_per_dn = 20000.0\n", "every pixel would read 0 DN"),
    ("[fusion]\ncell_size_m = 1e308\n", "fusion.cell_size_m: must be in (0, 100]"),
    ("[spacecraft]\nx_m = 1e308\n", "spacecraft.x_m"),
    ("[sensors.camera]\nresolution_px = 16384\nspp = 65536\nfov_deg = 40.0\n",
     "one Dr.Jit launch holds"),
    ("[sensors.lidar]\nbeams = 4096\nsubrays = 65536\nfov_deg = 40.0\n",
     "one Dr.Jit launch holds"),
    ("[sensors.camera]\njitter_corner_hz = 1e308\n", "sensors.camera.jitter_corner_hz"),
])
def test_absurd_study_numbers_refused_at_load(tmp_path, capsys, toml, text):
    study = tmp_path / "s.toml"
    study.write_text('[terrain]\nkind = "flat"\nsize_cells = 16\n' + toml
                     if not toml.startswith("[terrain]") else toml)
    out = tmp_path / "out"
    _refused(capsys, ["run", str(study), "--out", str(out)], out, text)


@pytest.mark.parametrize("sweep", ["", '[sweep]\n"terrain.size_cells" = [16, 16384]\n'])
def test_study_memory_uses_the_commands_estimate(tmp_path, capsys, small_machine, sweep):
    """size_cells 16384 at 1 mm cells is refused at load, from the scene's estimate, also
    when only one sample of the sweep has it."""
    study = tmp_path / "s.toml"
    size = 16 if sweep else 16384
    study.write_text(f'[terrain]\nkind = "flat"\nsize_cells = {size}\ncell_size_m = 0.001\n'
                     + sweep)
    out = tmp_path / "out"
    _refused(capsys, ["run", str(study), "--out", str(out)], out,
             "terrain.size_cells: the scene and truth of a sample's")


def test_study_fused_grid_memory(tmp_path, capsys, small_machine):
    study = tmp_path / "s.toml"
    study.write_text('[terrain]\nkind = "flat"\nsize_cells = 4096\ncell_size_m = 1.0\n'
                     "[fusion]\ncell_size_m = 0.001\n")
    out = tmp_path / "out"
    _refused(capsys, ["run", str(study), "--out", str(out)], out,
             "fusion.cell_size_m: a fused grid of")


@pytest.fixture
def hazard_map(tmp_path):
    from landsight.hazard.maps import HazardMap
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.products.mapfiles import write_hazard_map

    grid = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    (tmp_path / "maps").mkdir()
    return write_hazard_map(tmp_path / "maps" / "lidar.hazard.exr",
                            HazardMap(np.full((8, 8), 255.0), np.zeros((8, 8), bool), grid,
                                      "lidar", metadata={"altitude_m": 100.0}))


@pytest.mark.parametrize("argv,text", [
    (["--target-x", "1e300", "--allow-far-target"], "--target-x: must be in"),
    (["--target-y=1e308", "--allow-far-target"], "--target-y: must be in"),
    (["--target-x", "100"], "--allow-far-target accepts it"),
    (["--max-divert", "1e308"], "--max-divert: must be in"),
])
def test_select_far_targets(tmp_path, capsys, hazard_map, argv, text):
    _refused(capsys, ["select", "--hazard", str(hazard_map), *argv], tmp_path / "none", text)


@pytest.mark.parametrize("value,text", [("1e308", "must be in (0, 100]"),
                                        ("inf", "must be a finite number")])
def test_fuse_cell_size(tmp_path, capsys, hazard_map, value, text):
    out = tmp_path / "fused"
    _refused(capsys, ["fuse", str(hazard_map.parent), f"--grid-cell-size={value}", "--out",
                      str(out)], out, f"--grid-cell-size: {text}")


TINY = ["--terrain", "flat", "--terrain-size", "16"]


@pytest.mark.parametrize("argv,text", [
    (["render", *TINY, "--irradiance", "1e308"], "--irradiance: must be in (0, 136100]"),
    (["render", *TINY, "--gain-e-per-dn", "1e308"], "--gain-e-per-dn: must be in"),
    (["render", *TINY, "--gain-e-per-dn", "20000"], "every pixel would read 0 DN"),
    (["render", *TINY, "--resolution", "16384", "--spp", "65536", "--fov-deg", "40"],
     "--spp: 16384 x 16384 px x 65536 spp"),
    (["scan", "lidar", *TINY, "--beams", "4096", "--subrays", "65536", "--fov-deg", "40"],
     "--subrays: 4096 x 4096 beams x 65536 sub-rays"),
    (["scan", "lidar", *TINY, "--beams", "3x"], "--beams: must be N or ROWSxCOLS"),
    (["--threads", "abc", "truth", *TINY], "--threads: must be an integer"),
])
def test_commands_refuse_before_work(tmp_path, capsys, argv, text):
    out = tmp_path / "out"
    _refused(capsys, [*argv, "--out", str(out)], out, text)


def test_scan_rays_memory(tmp_path, capsys, small_machine):
    """Under the launch limit but over the memory: refused from the rays' estimate."""
    out = tmp_path / "out"
    _refused(capsys, ["scan", "lidar", *TINY, "--beams", "4096", "--subrays", "200",
                      "--fov-deg", "40", "--out", str(out)], out, "--subrays: casting")


def test_ortho_of_a_long_thin_dem(tmp_path, capsys):
    """A 3 x 100000 DEM orthorectifies (OpenCV's remap takes at most 32767 a side: tiled)."""
    from landsight.scenes.dem import load_dem, save_geotiff
    from landsight.scenes.grid import GeoGrid

    z = np.random.default_rng(0).normal(0, 0.01, (3, 100000)).astype(np.float32)
    dem = save_geotiff(tmp_path / "thin.tif", z, GeoGrid(0.0, 1.5, 0.5, 3, 100000))
    out = tmp_path / "out"
    assert main(["render", "--dem", str(dem), "--ortho", "--resolution", "32", "--spp", "1",
                 "--out", str(out)]) == 0
    ortho = load_dem(out / "camera_ortho.tif")
    assert ortho.shape == (3, 100000) and (~ortho.nodata_mask).any()
