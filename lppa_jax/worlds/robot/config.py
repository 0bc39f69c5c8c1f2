"""Everything about the simulated world a user may change, in one frozen (hashable, static) config.

Every value is SI (metres, seconds, radians, kilograms, newtons).  The reasons for each choice the
thesis leaves open are in docs/DESIGN.md ("World layout").
"""
from __future__ import annotations

import dataclasses
import math

REFLEX_TRIGGERS = ("gripper", "inner")
INTERACTION_ENDS = ("fixed", "settle", "rest")


@dataclasses.dataclass(frozen=True)
class WorldConfig:
    # --- object (§7: identity and place fixed) ---------------------------------------------------
    object_radius: float = 0.035          # m; the gripper (15.5 cm max opening) encloses it
    object_height: float = 0.12           # m
    object_mass: float = 0.3              # kg
    object_xy: tuple[float, float] = (0.68, 0.0)  # m, in front of the robot base (base at origin, facing +x);
                                          # the x of the 1 cm grid 0.65–0.69 that keeps most uniform
                                          # approach positions in reach (99.6 %, docs/DESIGN.md)

    # --- contacts: every object contact is an explicit <pair>, and a pair inherits nothing from the
    # MJCF's default classes, so scene.py writes these into every pair (tests read them back) -------
    object_friction: float = 1.0          # robot (fingers, palm, wrist, forearm) on the object: sliding
    table_friction: float = 1.0           # object on the table: sliding
    torsional_friction: float = 0.005     # m (both pairs)
    rolling_friction: float = 0.0001      # m (both pairs)
    contact_timeconst: float = 0.005      # s: solref[0]; MuJoCo floors it at 2 × timestep
    contact_dampratio: float = 1.0        # solref[1]
    contact_solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)

    # --- action sampling (§7.2) ------------------------------------------------------------------
    # θ relative to facing the motion: 0 draws θ uniform in [−π, π] (the thesis's literal sampling);
    # ρ ∈ (0, 1) draws the palm's angle to the direction of motion from a wrapped Cauchy of
    # concentration ρ (support still the whole circle).  A declared departure (docs/DESIGN.md).
    theta_concentration: float = 0.8     # the reference world's, found by experiments.calibrate
    approach_radius: float = 0.30         # m, imaginary cylinder around the object's axis
    approach_band_bottom: float = 0.05    # m above the table
    approach_band_height: float = 0.05    # m
    final_rise: float = 0.15              # m: final position = approach mirrored through the centre, raised

    # --- timing (physics budget: ≤ ~1000 steps per interaction; docs/DESIGN.md, "World layout") ----
    timestep: float = 0.0025              # s
    substeps: int = 12                    # physics steps per control period (control + reflex update rate)
    segment_waypoints: tuple[int, int, int] = (20, 20, 20)  # home→approach, approach→centre, centre→final
    reflex_pause_periods: int = 20        # the arm holds still this long after the reflex fires so the
                                          # fingers can close (docs/DESIGN.md, "World layout"): 0.6 s
    settle_periods: int = 8               # control periods after the last waypoint, holding the final
                                          # target, before the object pose is read
    interaction_end: str = "fixed"        # when an interaction's physics stops (docs/design/physics-cut.md):
                                          # "fixed": after n_periods, every one; "settle": settle_periods
                                          # after its last waypoint (which a reflex pause delays; withdrawn:
                                          # a push is read before it stops rolling); "rest": after that and
                                          # once its object is at rest with no robot contact

    # --- arm control ------------------------------------------------------------------------------
    arm_kp: float = 2500.0                # N·m/rad, position servo of base, shoulder, elbow (gravity-compensated)
    arm_damping: float = 60.0             # N·m·s/rad joint damping
    arm_force_limit: float = 330.0        # N·m (UR10 base/shoulder joint torque class)
    wrist_kp: float = 250.0               # N·m/rad, wrist servos
    wrist_damping: float = 4.0            # N·m·s/rad

    # --- gripper (Robotiq 3-Finger datasheet: stroke 155 mm, 22–110 mm/s, grip 15–60 N) --------------
    finger_close_speed: float = 1.0       # rad/s of the proximal joint ≈ 110 mm/s at the fingertip
    finger_kp: float = 15.0               # N·m/rad
    finger_damping: float = 0.3
    finger_force_limit: float = 3.0       # N·m per joint ≈ 60 N at a 5 cm lever
    # The gripper geoms whose contact with the object fires the grasp reflex (§7.1: "the time of contact
    # of the gripper with the object"): "gripper" = palm and all nine phalanges; "inner" = palm and the
    # proximal and middle phalanges (the surfaces that face an object inside the hand).
    reflex_trigger: str = "inner"         # the physically calibrated value (experiments.calibrate)

    # --- inverse kinematics -------------------------------------------------------------------------
    ik_iterations: int = 20           # 20, 25, 30 reach the same targets (15 loses 0.2 %)
    ik_tolerance: float = 1e-3            # m; larger residual ⇒ target unreachable (valid=False)

    @property
    def n_waypoints(self) -> int:
        return sum(self.segment_waypoints)

    @property
    def object_center(self) -> tuple[float, float, float]:
        return (self.object_xy[0], self.object_xy[1], self.object_height / 2)

    @property
    def steps_per_interaction(self) -> int:
        return self.n_periods * self.substeps

    @property
    def n_periods(self) -> int:
        """Control periods per interaction: 60 waypoints, the reflex pause (if used), the settle."""
        return self.n_waypoints + self.reflex_pause_periods + self.settle_periods

    def validate(self) -> "WorldConfig":
        """Raise ValueError naming the first out-of-range field; returns self."""
        checks = [
            ("object_radius", 0.01 <= self.object_radius <= 0.07, "in [0.01, 0.07] m (the gripper must enclose it)"),
            ("object_height", 0.04 <= self.object_height <= 0.30, "in [0.04, 0.30] m"),
            ("object_mass", 0.01 <= self.object_mass <= 5.0, "in [0.01, 5] kg"),
            ("approach_radius", 0.05 <= self.approach_radius <= 0.6, "in [0.05, 0.6] m"),
            ("timestep", 1e-4 <= self.timestep <= 0.005, "in [0.0001, 0.005] s"),
            ("substeps", 1 <= self.substeps <= 100, "in [1, 100]"),
            ("settle_periods", 0 <= self.settle_periods <= 200, "in [0, 200]"),
            ("interaction_end", self.interaction_end in INTERACTION_ENDS, f"one of {', '.join(INTERACTION_ENDS)}"),
            ("reflex_pause_periods", 0 <= self.reflex_pause_periods <= 200, "in [0, 200]"),
            ("segment_waypoints", len(self.segment_waypoints) == 3 and min(self.segment_waypoints) >= 1
             and sum(self.segment_waypoints) == 60, "three positive counts summing to 60 (§7.2)"),
            ("finger_close_speed", 0.05 <= self.finger_close_speed <= 20, "in [0.05, 20] rad/s"),
            ("ik_iterations", 1 <= self.ik_iterations <= 1000, "in [1, 1000]"),
            ("object_friction", 0.05 <= self.object_friction <= 3.0, "in [0.05, 3]"),
            ("table_friction", 0.05 <= self.table_friction <= 3.0, "in [0.05, 3]"),
            ("contact_timeconst", 2 * self.timestep <= self.contact_timeconst <= 0.1,
             f"in [2 × timestep = {2 * self.timestep}, 0.1] s (MuJoCo would silently raise a smaller one)"),
            ("contact_dampratio", 0.1 <= self.contact_dampratio <= 10.0, "in [0.1, 10]"),
            ("contact_solimp", len(self.contact_solimp) == 5 and 0 < self.contact_solimp[0] <= self.contact_solimp[1] < 1,
             "five numbers (dmin, dmax, width, midpoint, power) with 0 < dmin ≤ dmax < 1"),
            ("theta_concentration", 0.0 <= self.theta_concentration < 1.0, "in [0, 1)"),
            ("finger_force_limit", 0.05 <= self.finger_force_limit <= 20.0, "in [0.05, 20] N·m"),
            ("reflex_trigger", self.reflex_trigger in REFLEX_TRIGGERS, f"one of {', '.join(REFLEX_TRIGGERS)}"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"world config: {name}={getattr(self, name)!r} out of range; must be {allowed}")
        if math.hypot(*self.object_xy) < 0.35:
            raise ValueError(f"world config: object_xy={self.object_xy!r} too close to the robot base (< 0.35 m)")
        return self



# The world built from datasheet values alone (the Robotiq 3-Finger's speed and force, a plastic can on a
# table, stiff contacts) with θ as §7.2 draws it: the starting point of the calibration
# (experiments/calibrate.py) and the named world "robot-datasheet".
DATASHEET = WorldConfig(
    object_xy=(0.68, 0.0), object_radius=0.035, object_height=0.12, object_mass=0.3, object_friction=1.0, table_friction=1.0,
    contact_timeconst=0.005, finger_close_speed=1.0, finger_force_limit=3.0, reflex_trigger="gripper",
    reflex_pause_periods=20, theta_concentration=0.0,
)

# The three named worlds (README, "The world"; docs/results/calibration/ for how the first two were found):
# - "robot": the reference world and every command's default.  The datasheet world with the one
#   physical parameter the calibration moved (the reflex fires on the palm and the proximal and middle
#   phalanges), and the declared departure: θ drawn around facing the motion, wrapped Cauchy ρ = 0.8,
#   the smallest ρ of the grid that gives the thesis's grasp share of contacts (≈ 1/3).
# - "robot-literal": the same physics with θ uniform as §7.2 draws it (the physically calibrated world).
# - "robot-datasheet": datasheet values alone, θ uniform.
# - "robot-between": the reference physics with ρ = 0.6, the ρ of the calibration grid whose grasp share of
#   contacts (0.187) lies nearest the midpoint of robot-literal's and robot's (0.046 and 0.309 on the
#   calibration actions): the world between, for how the findings depend on the world (rule in
#   docs/design/learner.md, "Robustness runs", written before its runs).
DEFAULT = WorldConfig()
LITERAL = dataclasses.replace(DEFAULT, theta_concentration=0.0)
BETWEEN = dataclasses.replace(DEFAULT, theta_concentration=0.6)
WORLDS = {"robot": DEFAULT, "robot-literal": LITERAL, "robot-datasheet": DATASHEET, "robot-between": BETWEEN}
