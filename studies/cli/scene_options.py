"""The options ``render`` and ``demo`` share: terrain, sun, camera, rendering, and the
radiometric fidelity of ``render`` (reflectance, solar disc, detector, exposure, optics).

Declarations only: the values fill study-config sections in
:mod:`landsight.studies.cli.render` (:func:`~landsight.studies.cli.render.study_config`),
which validate them with the ranges the models declare.
"""

from __future__ import annotations

import argparse

from landsight.renderers.intrinsics import DEFAULT_IFOV_MRAD
from landsight.scenes.body import BODIES, TSI_1AU_W_M2
from landsight.scenes.surface import REFLECTANCE_MODELS
from landsight.studies.cli.options import (
    THREADS_RANGE,
    add_body_option,
    add_dem_read_option,
    add_terrain_options,
)
from landsight.studies.cli.sections import add_config_flag, add_config_option
from landsight.studies.config.study import (
    CameraConfig,
    SpacecraftConfig,
    StudyConfig,
    SunConfig,
    SurfaceConfig,
)
from landsight.studies.config.validation import allowed_interval

#: A nadir footprint spanning this fraction of the terrain's shorter side: the camera
#: height the render benchmarks fly (the commands fly ``spacecraft.altitude_m``).
FOOTPRINT_FILL = 0.95


def add_scene_options(p: argparse.ArgumentParser, with_sun: bool = True,
                      dem_read: bool = False) -> None:
    """Options shared by ``render`` and ``demo`` (``dem_read``: with ``--dem-read``), with
    the study's defaults (``terrain``, ``sun``, ``sensors.camera``, ``spacecraft``)."""
    g = p.add_argument_group("terrain")
    add_terrain_options(g, seed_option="--terrain-seed")
    if dem_read:
        add_dem_read_option(g)
    g.add_argument("--albedo", default=None, metavar="A|PATH",
                   help="albedo (Lambert), normal albedo (Lommel-Seeliger, lunar-Lambert) or "
                        "single-scattering albedo w (Hapke), "
                        f"{allowed_interval(SurfaceConfig, ['albedo'])} (default "
                        f"{SurfaceConfig.model_fields['albedo'].default:g}, or the "
                        "preset's); or PATH of a one-band albedo raster in the DEM's CRS, "
                        "resampled onto its grid (cells outside it keep the default)")
    add_config_option(g, "--normals", SurfaceConfig, "normals",
                      "shading normals: smooth (interpolated vertex normals) or faceted "
                      "(flat triangles); geometry and ground truth are the same",
                      "smooth|faceted")
    s = p.add_argument_group("sun and sky")
    if with_sun:
        add_config_option(s, "--sun-elevation", SunConfig, "elevation_deg",
                          "sun elevation, degrees", "DEG")
    add_config_option(s, "--sun-azimuth", SunConfig, "azimuth_deg",
                      "sun azimuth, degrees clockwise from north", "DEG")
    add_body_option(s)
    # the body's values, from scenes.body (a body 0.1 AU or farther from the sun)
    means = ", ".join(f"{b}: {BODIES[b].mean_irradiance_w_m2:g}" for b in ("mars", "moon"))
    add_config_option(s, "--irradiance", SunConfig, "irradiance_w_m2",
                      "solar irradiance, W/m^2", "W_M2",
                      default=f"default: the body's, {TSI_1AU_W_M2:g}/d^2 at "
                              f"--sun-distance-au d, else its mean, {means}")
    add_config_option(s, "--sky-fraction", SunConfig, "sky_fraction",
                      "weak diffuse sky as a fraction of the sun's irradiance", "F")
    c = p.add_argument_group("camera")
    add_config_option(c, "--altitude", SpacecraftConfig, "altitude_m",
                      "camera height above the terrain's median elevation, metres", "M")
    add_config_option(c, "--resolution", CameraConfig, "resolution_px",
                      "image width and height, pixels", "PX")
    fov = c.add_mutually_exclusive_group()
    add_config_option(fov, "--ifov-mrad", CameraConfig, "ifov_mrad",
                      "instantaneous field of view, mrad per pixel (field of view = "
                      "resolution * ifov)", "MRAD", default=f"default {DEFAULT_IFOV_MRAD:g}")
    add_config_option(fov, "--fov-deg", CameraConfig, "fov_deg",
                      "full field of view, degrees, instead of --ifov-mrad", "DEG",
                      default="default: resolution * ifov")
    for name in ("roll", "pitch", "yaw"):
        add_config_option(c, f"--{name}", SpacecraftConfig, f"{name}_deg",
                          f"camera {name}, degrees; all three 0: nadir, north up", "DEG")
    r = p.add_argument_group("rendering")
    add_config_option(r, "--spp", CameraConfig, "spp", "samples per pixel", "N")
    add_config_option(r, "--seed", StudyConfig, "seed",
                      "the study's seed: the sampler's and the sensor noise's random numbers "
                      "(a sample's, as in landsight run), and the terrain's unless "
                      "--terrain-seed", "N")
    add_config_option(r, "--integrator", CameraConfig, "integrator",
                      "direct (sun and sky, no interreflection) or path")
    add_config_option(r, "--max-depth", CameraConfig, "max_depth",
                      "path length for --integrator path", "N")
    # also accepted after the sub-command; SUPPRESS keeps the top-level value otherwise
    r.add_argument("--variant", default=argparse.SUPPRESS,
                   help="Mitsuba variant (cuda_ad_rgb, llvm_ad_rgb, scalar_rgb)")
    r.add_argument("--threads", default=argparse.SUPPRESS, metavar="N",
                   help=f"render worker threads, {THREADS_RANGE.describe()}")


#: Detector, exposure and optics options of ``render``: (option, sensors.camera key, help,
#: metavar); the range and default in the help are the config's.
DETECTOR_OPTIONS = (
    ("--gain-e-per-dn", "gain_e_per_dn", "conversion gain, electrons per DN", "E"),
    ("--read-noise-e", "read_noise_e", "read noise, electrons RMS", "E"),
    ("--dark-current-e-s", "dark_current_e_s", "dark current, electrons/s", "E_S"),
    ("--full-well-e", "full_well_e", "full-well capacity, electrons", "E"),
    ("--prnu", "prnu", "photo-response non-uniformity, relative std", "F"),
    ("--dsnu-e-s", "dsnu_e_s", "dark-signal non-uniformity, e-/s std", "E_S"),
    ("--fpn-seed", "fpn_seed", "seed of the fixed-pattern maps", "N"),
    ("--exposure", "exposure", "", ""),
    ("--auto-percentile", "auto_percentile", "auto-exposure: metered histogram percentile",
     "P"),
    ("--auto-target", "auto_target", "auto-exposure: where the percentile lands, fraction of "
                                     "the range", "F"),
    ("--psf", "psf", "point-spread function: none, gaussian or airy", None),
    ("--psf-sigma-px", "psf_sigma_px", "Gaussian PSF sigma, pixels", "PX"),
    ("--airy-radius-px", "airy_radius_px", "Airy PSF first dark ring radius, pixels", "PX"),
    ("--jitter-rate-mrad-s", "jitter_rate_mrad_s", "line-of-sight drift rate during the "
                                                   "exposure, mrad/s", "MRAD_S"),
    ("--jitter-direction-deg", "jitter_direction_deg", "drift direction on the image, "
                                                       "degrees from image right toward up",
     "DEG"),
    ("--jitter-rms-mrad-s", "jitter_rms_mrad_s", "RMS of the random attitude rate per axis, "
                                                 "mrad/s", "MRAD_S"),
    ("--jitter-corner-hz", "jitter_corner_hz", "corner frequency of the attitude-rate "
                                               "spectrum, Hz", "HZ"),
)

#: Reflectance models of ``--reflectance``.
REFLECTANCES = REFLECTANCE_MODELS


def add_fidelity_options(p: argparse.ArgumentParser) -> None:
    """Reflectance, solar disc, detector noise, exposure and optics options (``render``)."""
    f = p.add_argument_group("surface reflectance and solar disc")
    f.add_argument("--reflectance", default=None,
                   help=f"surface model: {', '.join(REFLECTANCES)} (default: the body's, "
                        "hapke with the moon preset on the moon and mercury, lambert on mars "
                        "and earth; with --regolith-preset alone, that preset body's)")
    f.add_argument("--regolith-preset", default=None, metavar="BODY",
                   help="documented parameter set of the model for moon or mars "
                        "(renderers.regolith; --albedo overrides its albedo; alone it also "
                        "picks the model: moon hapke, mars lambert)")
    f.add_argument("--reflectance-param", action="append", default=[], metavar="KEY=VALUE",
                   help="one model parameter, repeatable (lunar-lambert: L, L1, L2, L3; hapke: "
                        "phase=hg1|hg2, b, c, xi, theta_bar_deg, B0, h)")
    add_config_flag(f, "--sun-disc", SunConfig, "disc",
                    "sun as a disc (penumbrae; EXR gains shadow_fraction, 0-1)")
    means = ", ".join(f"{b} {BODIES[b].mean_distance_au:g}" for b in ("mars", "moon"))
    add_config_option(f, "--sun-distance-au", SunConfig, "distance_au",
                      "heliocentric distance, AU, within the body's perihelion-aphelion "
                      "range: sets the disc's size and the irradiance", "AU",
                      default=f"default: the body's mean, {means}")
    n = p.add_argument_group("detector, exposure and optics")
    add_config_flag(n, "--noise", CameraConfig, "noise",
                    "detector noise: shot, read, dark, PRNU/DSNU, full well (seeded by "
                    "--seed)")
    for option, key, text, metavar in DETECTOR_OPTIONS:
        if option == "--exposure":  # the mode and the time: a study camera's by default
            add_config_option(n, "--exposure", CameraConfig, "exposure_s",
                              "integration time in seconds, or auto (the --auto-percentile "
                              "of the valid pixels lands at --auto-target of the ADC range)",
                              "auto|SECONDS")
        else:
            add_config_option(n, option, CameraConfig, key, text, metavar)
