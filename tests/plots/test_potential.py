"""The potential apfsim_plot computes equals apfsim's own phi (printed by apfsim_phi)."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from apfsim_plot import model, potential
from apfsim_plot.params import Params, load_params
from apfsim_plot.reader import open_run
from conftest import CONFIGS

# The numpy code follows the same formulas in the same order as apfsim's C code, so the
# values agree to a few ulps; this bound leaves room for libm differences only.
RTOL = 1e-13


def apfsim_phi(tool, config, x, y) -> np.ndarray:
    pts = "".join(f"{a:.17g} {b:.17g}\n" for a, b in zip(x, y))
    done = subprocess.run([str(tool), str(config)], input=pts, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    out = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert out.shape == (len(x), 3), f"apfsim_phi printed {out.shape} values"
    assert np.array_equal(out[:, 0], x) and np.array_equal(out[:, 1], y)
    return out[:, 2]


def sample_points(params: Params, extent, n=45):
    """The contour grid of plot_potential (n x n) plus special points: the target, the
    centres and boundary points of every disc, points just inside/outside them."""
    _, X, Y, Z = potential.compute_grid(params, None, n, extent)
    xs, ys = [X.ravel()], [Y.ravel()]
    xs.append([params.target[0]])
    ys.append([params.target[1]])
    discs = ([params.workspace] if params.workspace is not None else []) + params.obstacles
    a = np.linspace(0, 2 * np.pi, 13)
    for d in discs:
        for s in (0.0, 0.5, 1 - 1e-9, 1.0, 1 + 1e-9, 1.01):
            xs.append(d.center[0] + s * d.radius * np.cos(a))
            ys.append(d.center[1] + s * d.radius * np.sin(a))
    return np.concatenate(xs), np.concatenate(ys)


def check_against_apfsim(tool, config, params, extent):
    x, y = sample_points(params, extent)
    want = apfsim_phi(tool, config, x, y)
    ours = model.phi(params, x, y)                       # apfsim's semantics
    masked = model.phi(params, x, y, outside=np.nan)     # what the plots draw
    free = model.free_space(params, x, y)
    assert free.any() and np.isfinite(want).all()
    np.testing.assert_allclose(ours, want, rtol=RTOL, atol=1e-300)
    # The plots mask exactly the points outside free space, and draw apfsim's phi
    # everywhere else.
    assert np.array_equal(np.isnan(masked), ~free)
    np.testing.assert_allclose(masked[free], want[free], rtol=RTOL, atol=1e-300)
    if params.potential == "navigation":
        assert np.all(want[~free] == 1.0)
    # And the grid plot_potential itself computes, point by point.
    _, X, Y, Z = potential.compute_grid(params, None, 45, extent)
    g = np.isfinite(Z.ravel())
    np.testing.assert_allclose(Z.ravel()[g], want[: Z.size][g], rtol=RTOL, atol=1e-300)
    return x, y, want, free


def test_phi_of_the_run(phi_tool, run_dir):
    params = open_run(run_dir).params
    extent = model.plot_extent(params)
    check_against_apfsim(phi_tool, run_dir / "run.cfg", params, extent)


@pytest.mark.parametrize("config", ["case1_quadratic.cfg", "case2_navigation.cfg"])
def test_phi_of_the_configs(phi_tool, apfsim_tool, config):
    params = load_params(CONFIGS / config)
    extent = model.plot_extent(params)
    check_against_apfsim(phi_tool, CONFIGS / config, params, extent)


MANY_OBSTACLES = """\
# 50 obstacles in a large workspace: prod beta_k (each up to ~4e6) overflows a double,
# so phi must be evaluated in logarithms.
simulation: {{ t_end = 1.0; steps = 10; }};
potential: {{ type = "navigation"; target = [0.0, -1500.0]; kappa = {kappa};
             workspace = {{ center = [0.0, 0.0]; radius = 2000.0; }};
             obstacles = ( {obstacles} ); }};
control: {{ law = "normalized"; gain = 1.0; damping = 1.0; }};
formation: {{ stiffness = 1.0; edges = "complete"; rest_length = 1.0; }};
robots = ( {{ name = "A"; position = [0.0, 1500.0]; }},
           {{ name = "B"; position = [1.0, 1500.0]; }} );
"""


@pytest.mark.parametrize("kappa", [1.6, 100.0])
def test_phi_with_50_obstacles(phi_tool, apfsim_tool, tmp_path, kappa):
    obstacles = ", ".join(
        f'{{ center = [{-1200.0 + 250.0 * (k % 10):.1f}, {-600.0 + 300.0 * (k // 10):.1f}]; '
        f'radius = {20.0 + k:.1f}; }}' for k in range(50))
    config = tmp_path / "many.cfg"
    config.write_text(MANY_OBSTACLES.format(kappa=kappa, obstacles=obstacles))
    params = load_params(config)
    assert len(params.obstacles) == 50
    # The naive product of the betas overflows at most points: the test is meaningful.
    x, y = sample_points(params, model.plot_extent(params))
    with np.errstate(over="ignore", invalid="ignore"):
        naive = np.prod([np.abs(b) for b in model.betas(params, x, y)], axis=0)
    assert np.isinf(naive).mean() > 0.3
    _, _, want, free = check_against_apfsim(phi_tool, config, params,
                                            model.plot_extent(params))
    inside = want[free]
    assert np.all((inside >= 0) & (inside <= 1 + 1e-12))
    # No underflow to 0 away from the target (the naive formula gives 0 where the
    # product overflows); with a large kappa phi spreads over [0, 1].
    away = free & ((x - params.target[0]) ** 2 + (y - params.target[1]) ** 2 > 0)
    assert np.all(want[away] > 0) and np.all(model.phi(params, x, y)[away] > 0)
    if kappa >= 10:
        assert np.ptp(inside) > 0.1, "phi is flat: underflow or overflow"


MINIMAL = """\
# Only what has no default: apfsim --check resolves the defaults (target (0, 0), kappa,
# workspace center), which apfsim_plot reads; the potential must be apfsim's.
simulation: { t_end = 1.0; steps = 10; };
potential: { type = "navigation"; workspace = { radius = 6.0; };
             obstacles = ( { center = [2.0, 1.0]; radius = 0.5; } ); };
robots = ( { name = "A"; position = [-3.0, 0.0]; }, { name = "B"; position = [-3.0, 1.0]; } );
"""


def test_phi_with_defaults(phi_tool, apfsim_tool, tmp_path):
    config = tmp_path / "minimal.cfg"
    config.write_text(MINIMAL)
    params = load_params(config)
    check_against_apfsim(phi_tool, config, params, model.plot_extent(params))
