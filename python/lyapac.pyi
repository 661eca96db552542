"""Type stubs of the lyapac Python module (python/src/*.cc). Arrays are float64 numpy arrays;
shapes are given in the docstrings of the module itself (help(lyapac.Model.fk))."""
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

__version__: str
__git_revision__: str

class Model:
    """A UR arm (ur/model.h) with its kinematics workspace."""
    name: str
    frame: str
    q_min: Array
    q_max: Array
    qd_max: Array
    dh: List[Dict[str, float]]
    def fk(self, q: ArrayLike) -> Array: ...  # (4, 4) TCP pose
    def position(self, q: ArrayLike) -> Array: ...  # (3,)
    def jacobian(self, q: ArrayLike) -> Array: ...  # (3, 6)
    def geometric_jacobian(self, q: ArrayLike) -> Array: ...  # (6, 6)
    def ik(self, T: ArrayLike, seed: Optional[ArrayLike] = None) -> List[Dict[str, Any]]: ...
    def ik_nearest(self, T: ArrayLike, seed: ArrayLike) -> Optional[Dict[str, Any]]: ...
    def branch_of(self, q: ArrayLike) -> str: ...
    def fk_second_derivative_bound(self) -> float: ...

def model(name: str = "ur10", frame: str = "base") -> Model: ...
def model_names() -> List[str]: ...

class Reference:
    """Reference trajectory options (controller/trajectory.h); a view into its Scenario."""
    type: str
    center_m: Array
    axis_sin_m: Array
    axis_cos_m: Array
    angular_speed_rad_s: float
    phase_rad: float
    radius_m: float
    normal: Array
    start_m: Array
    end_m: Array
    line_duration_s: float
    csv_path: str
    def __init__(self) -> None: ...
    def validate(self) -> None: ...

class Scenario:
    """A run spec (scenarios/scenario.h)."""
    name: str
    description: str
    controller: str
    controllers: List[str]
    duration_s: float
    seed: int
    verify_samples: int
    source_path: str
    sample_time_s: float
    Q: Array
    R: Array
    q0: Array
    speed_limit_mode: str
    feedforward: str
    model: Model
    reference: Reference
    overrides: List[str]  # set by load_scenario / parse_scenario
    def __init__(self) -> None: ...
    def option_sections(self) -> List[str]: ...
    def options(self, section: str) -> Dict[str, Any]: ...
    def set_options(self, section: str, values: Dict[str, Any]) -> None: ...
    def validate(self) -> None: ...
    def to_yaml(self) -> str: ...
    def copy(self) -> "Scenario": ...

def load_scenario(path: str, overrides: Sequence[str] = ...) -> Scenario: ...
def parse_scenario(text: str, overrides: Sequence[str] = ..., base_dir: str = ".") -> Scenario: ...
def controller_names() -> List[str]: ...

class StepOutput:
    status: str
    psi: float
    clamped: bool
    limited_joints: int
    critic_flags: int
    filter_flags: int
    actor_norm: float
    critic_norm: float
    u: Array
    u_raw: Array
    u_d: Array
    u_actor: Array
    x: Array
    e: Array
    G: Array
    e_next: Array
    J: Array
    lambda_hat: Array
    u_star: Array

class LyapunovFilter:
    constants: Dict[str, Any]
    def __init__(self, model: Model, sample_time_s: float, Q: ArrayLike, R: ArrayLike,
                 alpha: float = ..., ball_radius_m: float = ..., remainder_bound_m: float = 0.0,
                 include_remainder: bool = True) -> None: ...
    def __call__(self, u_hat: ArrayLike, e: ArrayLike, G: ArrayLike, J: ArrayLike,
                 u_prev: Optional[ArrayLike] = None) -> Dict[str, Any]: ...
    def constraint(self, u: ArrayLike, e: ArrayLike, G: ArrayLike, J: ArrayLike) -> float: ...

class Controller:
    name: str
    learns: bool
    lyapunov_filter: Optional[LyapunovFilter]
    def __call__(self, k: int, q: ArrayLike, x_d: ArrayLike, x_d_next: ArrayLike) -> StepOutput: ...
    def reset(self) -> None: ...

class Curve:
    def __call__(self, t: float) -> Array: ...
    def positions(self, t: ArrayLike) -> Array: ...

def make_controller(scenario: Scenario, name: Optional[str] = None) -> Controller: ...
def make_reference(scenario: Scenario) -> Curve: ...
def simulate(scenario: Scenario, controller: Optional[str] = None,
             duration_s: Optional[float] = None, seed: Optional[int] = None,
             out: Optional[str] = None) -> Dict[str, Any]: ...
def step_status_names() -> List[str]: ...
def filter_flag_names() -> Dict[str, int]: ...

class TrackingProblem:
    horizon: int
    sample_time_s: float
    x_d: Array
    u_d: Array
    q0: Array
    def __init__(self, model: Model, sample_time_s: float, Q: ArrayLike, R: ArrayLike,
                 q0: ArrayLike, x_d: ArrayLike, u_d: Optional[ArrayLike] = None,
                 Q_terminal: Optional[ArrayLike] = None, enforce_position_limits: bool = False,
                 enforce_speed_limits: bool = False, q_min: Optional[ArrayLike] = None,
                 q_max: Optional[ArrayLike] = None, qd_max: Optional[ArrayLike] = None) -> None: ...
    def rollout(self, u: ArrayLike) -> Array: ...
    def cost(self, u: ArrayLike, q: Optional[ArrayLike] = None) -> float: ...
    def stage_costs(self, u: ArrayLike) -> Array: ...
    def reduced_gradient(self, u: ArrayLike) -> Tuple[float, Array]: ...

def tracking_problem(scenario: Scenario, horizon_steps: int) -> TrackingProblem: ...
def solve(problem: TrackingProblem, backend: str = "riccati",
          initial_u: Optional[ArrayLike] = None,
          options: Dict[str, Any] = ...) -> Dict[str, Any]: ...

def train(scenario: Scenario, *, seed: Optional[int] = None, threads: int = 0,
          horizon_s: float = 20.0, data_end_s: float = 16.0, label_horizon_s: float = 8.0,
          perturbation_rad: float = 0.03, perturbation_every: int = 50, perturbations: int = 2,
          label_steps: int = 10, ridge: float = 1e-8, gate_low_m: float = 0.002,
          gate_high_m: float = 0.01, out: Optional[str] = None) -> Dict[str, Any]: ...

def gap(scenario: Scenario, horizon_s: float = 1.0, controllers: Optional[Sequence[str]] = None,
        backend: str = "riccati", initial_guess: str = "multi-start",
        starts: Optional[int] = None, seed: Optional[int] = None, threads: int = 0,
        speed_limits: Optional[bool] = None, position_limits: bool = True,
        ipopt_check: bool = True, nlopt_check: bool = False, out: Optional[str] = None,
        expect_gap_below: Optional[float] = None, junit: Optional[str] = None,
        deadline_s: Optional[float] = None, deadline_radius_m: float = 0.01) -> Dict[str, Any]: ...
def verify(scenario: Scenario, *, threads: int = 1, expect: Optional[Dict[str, str]] = None,
           out: Optional[str] = None, junit: Optional[str] = None, **options: Any) -> Dict[str, Any]: ...
def certify(scenario: Scenario, *, threads: int = 1, max_depth: int = 40, base_depth: int = 10,
            max_boxes: int = 2000000, volume_samples: int = 20000, seed_margin_rad: float = 0.0,
            expect: Optional[Dict[str, str]] = None, out: Optional[str] = None,
            junit: Optional[str] = None) -> Dict[str, Any]: ...
def check_certificate(certificate: Union[Dict[str, Any], str]) -> Dict[str, Any]: ...
def claim_ids(source: str = "verify") -> List[str]: ...

class UrSim:
    running: bool
    rtde_port: int
    script_port: int
    dashboard_port: int
    primary_port: int
    def __init__(self, model: str = "ur10", rate_hz: Optional[float] = None,
                 q0: Optional[ArrayLike] = None, lockstep: bool = False,
                 max_runtime_s: float = 0.0) -> None: ...
    def start(self) -> None: ...
    def stop(self) -> None: ...
    def state(self) -> Dict[str, Any]: ...
    def stats(self) -> Dict[str, Any]: ...
    def __enter__(self) -> "UrSim": ...
    def __exit__(self, *args: Any) -> None: ...
