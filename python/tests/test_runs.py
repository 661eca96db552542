"""lyapac.gap / verify / certify / check_certificate: the CLI's verbs, bit for bit, GIL released."""
import json
import os
import threading
import time

import pytest

import lyapac
from conftest import PAPER_SIM, run_cli


def test_gap_optimum_bit_equal_to_cli(cli, tmp_path):
    out = str(tmp_path / "gap")
    run_cli(cli, "gap", "scenarios/paper-sim.yaml", "--horizon-s", "1", "--out", out)
    with open(os.path.join(out, "gap.json")) as f:
        ref = json.load(f)
    g = lyapac.gap(lyapac.load_scenario("scenarios/paper-sim.yaml"), horizon_s=1.0)
    assert g["optimal_cost"] == ref["optimal_cost"]
    assert g["status"] == ref["status"]
    for name, c in ref["controllers"].items():
        assert g["controllers"][name]["cost"] == c["cost"], name
        assert g["controllers"][name]["relative_gap"] == c["relative_gap"], name
    assert [o["cost"] for o in g["ground_truth"]["local_optima"]] == \
        [o["cost"] for o in ref["ground_truth"]["local_optima"]]


def test_gap_releases_the_gil(paper_sim):
    """A Python thread keeps counting while the gap solves (pybind11 gil_scoped_release)."""
    counts = {"during": 0}
    running = threading.Event()
    done = threading.Event()

    def count():
        while not done.is_set():
            if running.is_set():
                counts["during"] += 1

    t = threading.Thread(target=count)
    t.start()
    running.set()
    start = time.perf_counter()
    g = lyapac.gap(paper_sim, horizon_s=0.2, controllers=["clik"], starts=2, ipopt_check=False)
    elapsed = time.perf_counter() - start
    done.set()
    t.join()
    assert g["optimal"]
    # Without the release the thread could not run at all during the call; a Python loop counts
    # millions per second, so even a 2-core machine under load gives far more than this.
    assert counts["during"] > 1000, (counts, elapsed)


def test_gap_expectations_and_bad_input(paper_sim, tmp_path):
    junit = str(tmp_path / "gap.xml")
    g = lyapac.gap(paper_sim, horizon_s=0.2, controllers=["clik", "dls"], starts=1,
                   ipopt_check=False, expect_gap_below=10.0, junit=junit)
    e = g["expectations"]
    assert [c["id"] for c in e["cases"]] == ["gap_below:clik", "gap_below:dls"]
    assert e["all_met"] is True and os.path.exists(junit)
    with pytest.raises(ValueError, match="expect-gap-below|threshold|> 0"):
        lyapac.gap(paper_sim, horizon_s=0.2, expect_gap_below=-1.0)
    with pytest.raises(ValueError, match="controller"):
        lyapac.gap(paper_sim, horizon_s=0.2, controllers=["klik"])
    with pytest.raises(ValueError, match="horizon"):
        lyapac.gap(paper_sim, horizon_s=-1.0)


def test_gap_deadline_as_the_cli(cli, tmp_path):
    """deadline_s / deadline_radius_m are the CLI's --deadline-s / --deadline-radius-m."""
    out = str(tmp_path / "gap")
    args = ["--horizon-s", "0.04", "--controllers", "clik", "--backend", "ipopt"]
    run_cli(cli, "gap", "scenarios/paper-sim.yaml", *args, "--deadline-s", "0.03",
            "--deadline-radius-m", "1.46", "--out", out)
    with open(os.path.join(out, "gap.json")) as f:
        ref = json.load(f)
    g = lyapac.gap(lyapac.load_scenario("scenarios/paper-sim.yaml"), horizon_s=0.04,
                   controllers=["clik"], backend="ipopt", deadline_s=0.03, deadline_radius_m=1.46)
    assert g["deadline"] == ref["deadline"] == {"time_s": 0.03, "step": 15, "radius_m": 1.46}
    assert g["optimal_cost"] == ref["optimal_cost"]
    with pytest.raises(ValueError, match="backend: expected ipopt"):
        lyapac.gap(lyapac.load_scenario("scenarios/paper-sim.yaml"), horizon_s=0.04,
                   controllers=["clik"], deadline_s=0.03)


SMALL_VERIFY = dict(samples=200, jacobian_samples=500, falsify_local_evals=20,
                    falsify_global_evals=40, discretization_states=10, trajectory_duration_s=1.0)


def test_verify_with_expectations(paper_sim, tmp_path):
    v = lyapac.verify(paper_sim, threads=2, expect={"gamma_condition": "holds"},
                      out=str(tmp_path / "v"), **SMALL_VERIFY)
    ids = [x["id"] for x in v["verdicts"]]
    assert "bound_21" in ids and "lambda_J" in v
    case = [c for c in v["expectations"]["cases"] if c["id"] == "gamma_condition"][0]
    assert case["expected"] and case["met"] == (case["verdict"]["status"] == "holds")
    with open(tmp_path / "v" / "verify.json") as f:
        on_disk = json.load(f)
    assert on_disk["lambda_J"] == v["lambda_J"]
    assert on_disk["verdicts"] == v["verdicts"]


def test_verify_bad_input(paper_sim):
    with pytest.raises(ValueError, match="bound_2l|unknown claim|nearest"):
        lyapac.verify(paper_sim, expect={"bound_2l": "holds"}, samples=10)
    with pytest.raises(ValueError, match="holds|fails"):
        lyapac.verify(paper_sim, expect={"bound_21": "maybe"}, samples=10)
    with pytest.raises(ValueError, match="sample: unknown verify option"):
        lyapac.verify(paper_sim, sample=10)
    with pytest.raises(ValueError, match="skip: expected stage names"):
        lyapac.verify(paper_sim, skip=["nothing"], samples=10)
    assert "bound_21" in lyapac.claim_ids("verify")


def test_certify_and_check(tmp_path):
    s = lyapac.load_scenario(PAPER_SIM)
    c = lyapac.certify(s, threads=2, expect={"certificate": "holds"}, out=str(tmp_path / "c"))
    assert c["holds"] is True
    assert c["expectations"]["all_met"]
    assert len(c["run_reasons"]) == len(c["runs"])
    check = lyapac.check_certificate(c)
    assert check["passed"], check["report"]
    again = lyapac.check_certificate(str(tmp_path / "c"))
    assert again["passed"] and again["joint_leaves_checked"] == check["joint_leaves_checked"]
    # `certify --seed-margin`: more seeds around the run, recorded; a negative one is refused.
    m = lyapac.certify(s, threads=2, seed_margin_rad=0.01, volume_samples=0)
    assert m["holds"] is True
    assert m["search"]["joints"]["seed_margin_rad"] == 0.01
    assert m["search"]["joints"]["seeds"] > 10 * c["search"]["joints"]["seeds"]
    with pytest.raises(ValueError, match="--seed-margin"):
        lyapac.certify(s, seed_margin_rad=-1.0)


def test_ur_sim_start_stop():
    import socket
    with lyapac.UrSim("ur10") as sim:
        assert sim.running and sim.dashboard_port > 0
        with socket.create_connection(("127.0.0.1", sim.dashboard_port), timeout=5) as s:
            greeting = s.recv(200).decode()
        assert "Dashboard" in greeting or "Connected" in greeting
        assert sim.state()["q"] == [0.0] * 6
    assert not sim.running


def test_train_matches_the_cli_and_its_weights_load(cli, tmp_path):
    """train() writes the weights `lyapac train` writes (same A, bit for bit, same seed) and a
    scenario loads them with the ac_certified.weights key."""
    small = dict(horizon_s=1.0, data_end_s=1.0, label_horizon_s=0.3, perturbation_every=100)
    s = lyapac.load_scenario(PAPER_SIM)
    out = str(tmp_path / "py.json")
    w = lyapac.train(s, seed=3, out=out, **small)
    assert len(w["A"]) == 6 and len(w["A"][0]) == 55
    assert w["provenance"]["seed"] == 3
    assert w["training"]["solves_failed"] == 0
    cli_out = str(tmp_path / "cli.json")
    run_cli(cli, "train", PAPER_SIM, "--horizon-s", "1", "--data-end-s", "1",
            "--label-horizon-s", "0.3", "--perturbation-every", "100", "--seed", "3",
            "--out", cli_out)
    with open(cli_out) as f:
        c = json.load(f)
    assert c["A"] == w["A"]
    assert c["provenance"]["scenario_hash"] == w["provenance"]["scenario_hash"]
    trained = lyapac.load_scenario(PAPER_SIM, overrides=["ac_certified.weights=" + out])
    assert trained.options("ac_certified")["weights"] == out
    # set_options loads (and checks) the file, or clears the weights with "".
    plain = lyapac.load_scenario(PAPER_SIM)
    plain.set_options("ac_certified", {"weights": out})
    assert plain.options("ac_certified")["weights"] == out
    assert lyapac.simulate(plain, "ac-certified", duration_s=0.2)["summary"] == \
        lyapac.simulate(trained, "ac-certified", duration_s=0.2)["summary"]
    plain.set_options("ac_certified", {"weights": ""})
    assert plain.options("ac_certified")["weights"] == ""
    with pytest.raises(ValueError, match="trained for model ur10, T = 0.002"):
        other = lyapac.load_scenario(PAPER_SIM, overrides=["sample_time_s=0.008"])
        other.set_options("ac_certified", {"weights": out})
    with pytest.raises(ValueError, match="perturbation_every"):
        lyapac.train(s, perturbation_every=0)
