"""lyapac.Scenario: loading with overrides, typed fields, option sections, the YAML round trip."""
import numpy as np
import pytest

import lyapac
from conftest import PAPER_SIM


def test_load_paper_sim_typed_fields(paper_sim):
    s = paper_sim
    assert s.name == "paper-sim"
    assert s.sample_time_s == 0.002
    assert s.Q.shape == (3, 3) and s.R.shape == (6, 6)
    assert np.array_equal(s.q0, np.zeros(6))
    assert s.model.name == "ur10"
    assert s.reference.type == "ellipse"
    assert "clik" in s.controllers
    assert s.source_path.endswith("paper-sim.yaml")


def test_yaml_round_trip(paper_sim):
    text = paper_sim.to_yaml()
    again = lyapac.parse_scenario(text)
    assert again.to_yaml() == text
    assert np.array_equal(again.R, paper_sim.R)


def test_overrides_as_the_cli_set(paper_sim):
    s = lyapac.load_scenario(PAPER_SIM, overrides=["clik.gain_1_s=3", "reference.center_m.2=1.1"])
    assert s.options("clik")["gain_1_s"] == 3.0
    assert s.reference.center_m[2] == 1.1
    assert s.overrides == ["clik.gain_1_s=3", "reference.center_m.2=1.1"]
    assert paper_sim.options("clik")["gain_1_s"] == 5.0


def test_bad_override_names_the_field():
    with pytest.raises(ValueError, match="clik.gain_1_s"):
        lyapac.load_scenario(PAPER_SIM, overrides=["clik.gain_1_s=fast"])


def test_malformed_override_is_value_error():
    with pytest.raises(ValueError):
        lyapac.load_scenario(PAPER_SIM, overrides=["no-equals-sign"])


def test_missing_file_names_where_it_looked():
    with pytest.raises(ValueError, match="looked in"):
        lyapac.load_scenario("scenarios/does-not-exist.yaml")


def test_set_options_and_read_back(paper_sim):
    s = paper_sim
    s.set_options("clik", {"gain_1_s": 7.5})
    assert s.options("clik") == {"gain_1_s": 7.5}
    assert "gain_1_s: 7.5" in s.to_yaml()
    assert "clik" in s.option_sections() and "ac_certified" in s.option_sections()


def test_set_options_bad_value_names_field_and_changes_nothing(paper_sim):
    with pytest.raises(ValueError, match=r"clik\.gain_1_s: expected a finite number"):
        paper_sim.set_options("clik", {"gain_1_s": float("nan")})
    with pytest.raises(ValueError, match=r"dls\.damping"):
        paper_sim.set_options("dls", {"gain_1_s": 1.0, "damping_m": "wide"})
    assert paper_sim.options("dls")["gain_1_s"] == 5.0


def test_set_options_unknown_key_and_section(paper_sim):
    with pytest.raises(ValueError, match=r"clik\.gian_1_s: unknown option"):
        paper_sim.set_options("clik", {"gian_1_s": 1.0})
    with pytest.raises(ValueError, match="section: expected one of"):
        paper_sim.options("klik")


def test_build_a_run_without_yaml():
    s = lyapac.Scenario()
    s.validate()
    s.model = lyapac.model("ur5e")
    s.q0 = [0.0, -1.2, 1.3, -1.6, -1.57, 0.3]
    s.reference.type = "circle"
    s.reference.center_m = lyapac.model("ur5e").position(s.q0)
    s.reference.radius_m = 0.05
    s.duration_s = 0.2
    s.controller = "clik"
    s.validate()
    run = lyapac.simulate(s)
    assert run["q"].shape == (100, 6)


def test_field_setters_check_shape_and_values():
    s = lyapac.Scenario()
    with pytest.raises(ValueError, match=r"q0: expected shape \(6,\)"):
        s.q0 = [0.0, 1.0]
    with pytest.raises(ValueError, match=r"Q\[4\]: expected a finite value"):
        s.Q = [[1, 0, 0], [0, float("inf"), 0], [0, 0, 1]]
    with pytest.raises(ValueError, match="center_m"):
        s.reference.center_m = [1.0]
    s.sample_time_s = -1.0
    with pytest.raises(ValueError, match="sample_time_s"):
        s.validate()


def test_copy_is_independent(paper_sim):
    import copy
    c = copy.deepcopy(paper_sim)
    c.set_options("clik", {"gain_1_s": 2.0})
    r0 = paper_sim.reference.radius_m
    c.reference.radius_m = r0 + 0.1
    assert paper_sim.options("clik")["gain_1_s"] == 5.0
    assert paper_sim.reference.radius_m == r0
