"""bondsim.sweep: grids, Monte Carlo, local processes and a Dask cluster."""

import numpy as np
import pytest
import scipy.stats

import bondsim as bs


def charge(rc_params):
    return 1 - np.exp(-2.0 / (rc_params["R1"] * rc_params["C1"]))


def test_grid_in_parallel_processes_matches_closed_form(rc):
    table = bs.sweep(rc, {"R1": [1, 2], "C1": [0.5, 1.0]}, 2.0, {"q": "final(q_C1)"},
                     inputs={"E": 1.0}, processes=2, progress=False)
    assert len(table) == 4
    for row in table.rows:
        assert row["error"] == ""
        assert row["q"] == pytest.approx(row["C1"] * charge(row), rel=1e-5)


def test_monte_carlo_is_reproducible_and_serial_equals_parallel(rc):
    space = {"R1": scipy.stats.uniform(1, 1), "C1": [1.0]}
    a = bs.sweep(rc, space, 1.0, {"peak": "peak(i)"}, samples=8, seed=3, inputs={"E": 1.0},
                 processes=1, progress=False)
    b = bs.sweep(rc, space, 1.0, {"peak": "peak(i)"}, samples=8, seed=3, inputs={"E": 1.0},
                 processes=2, progress=False)
    np.testing.assert_allclose(a["R1"], b["R1"])
    np.testing.assert_allclose(a["peak"], 1 / a["R1"], rtol=1e-6)  # i(0) = E/R
    np.testing.assert_allclose(a["peak"], b["peak"])


def test_failed_runs_are_rows_with_their_error(rc):
    table = bs.sweep(rc, {"R1": [1.0]}, 1.0, {"q": "final(q_C1)"}, processes=1,
                     progress=False)  # C1 has no value
    assert np.isnan(table["q"][0]) and "C1" in table["error"][0]


def test_dask_local_cluster(rc):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        table = bs.sweep(rc, {"R1": [1.0, 2.0], "C1": [1.0]}, 2.0, {"q": "final(q_C1)"},
                         inputs={"E": 1.0}, client=client, progress=False)
    np.testing.assert_allclose(table["q"], [charge({"R1": 1, "C1": 1}),
                                            charge({"R1": 2, "C1": 1})], rtol=1e-5)


def test_a_system_swept_again_on_a_client_is_shipped_once(rc):
    """The scattered (System, code) pair is kept per System, client and code: a second
    sweep reuses it (the inputs travel with the runs), another System ships its own, and
    every table stays right (the closed form of the RC charge)."""
    distributed = pytest.importorskip("distributed")
    from bondsim.simulate import sweep as sweep_module

    space = {"R1": [1.0, 2.0], "C1": [1.0]}
    expected = [charge({"R1": 1, "C1": 1}), charge({"R1": 2, "C1": 1})]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        first = bs.sweep(rc, space, 2.0, {"q": "final(q_C1)"}, inputs={"E": 1.0},
                         client=client, progress=False)
        [(future, _)] = sweep_module._SCATTERED[rc].values()
        second = bs.sweep(rc, space, 2.0, {"q": "final(q_C1)"}, inputs={"E": 1.0},
                          client=client, progress=False)
        assert [f for f, _ in sweep_module._SCATTERED[rc].values()] == [future]
        doubled = bs.sweep(rc, space, 2.0, {"q": "final(q_C1)"}, inputs={"E": 2.0},
                           client=client, progress=False)
        assert [f for f, _ in sweep_module._SCATTERED[rc].values()] == [future]
        other = rc.replace(params={"C1": 0.5})
        halved = bs.sweep(other, {"R1": [1.0, 2.0]}, 2.0, {"q": "final(q_C1)"},
                          inputs={"E": 1.0}, client=client, progress=False)
        assert [f for f, _ in sweep_module._SCATTERED[other].values()] != [future]
    np.testing.assert_array_equal(first["q"], second["q"])
    np.testing.assert_allclose(first["q"], expected, rtol=1e-5)
    np.testing.assert_allclose(doubled["q"], 2 * np.array(expected), rtol=1e-5)
    np.testing.assert_allclose(halved["q"], [0.5 * charge({"R1": 1, "C1": 0.5}),
                                             0.5 * charge({"R1": 2, "C1": 0.5})], rtol=1e-5)


def test_bad_sweep_arguments(rc):
    with pytest.raises(bs.ModelError, match="unknown parameter 'L'"):
        bs.sweep(rc, {"L": [1]}, 1.0)
    with pytest.raises(bs.ModelError, match="metric"):
        bs.sweep(rc, {"R1": [1]}, 1.0, {"q": "median(q_C1)"})
    with pytest.raises(bs.ModelError, match="samples="):
        bs.sweep(rc, {"R1": scipy.stats.uniform(1, 1)}, 1.0)
    with pytest.raises(bs.ModelError, match="unknown option"):
        bs.sweep(rc, {"R1": [1]}, 1.0, solver="x")
