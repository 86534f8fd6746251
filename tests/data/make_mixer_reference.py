"""Write ``reference_metrics_mixer.json``: paper-plant runs whose rotors clip or fail.

Run from the repository root at the commit to be recorded (the file stores it):
``python tests/data/make_mixer_reference.py``. The metrics pin what the mixer does on the
paper plant (clipping to [Ωmin², Ωmax²], rotor effectiveness, the non-physical flag of
ideal actuators) at a commit before the mixer became a pass over the lanes.
"""

import numpy as np
from make_reference_metrics import write_reference

X0 = np.zeros(12)
X0[[0, 2, 4, 8]] = (0.6, -0.5, 1.0, 2.0)  # tilted, turned and off to the side: rotors clip
X0_MIRRORED = X0 * np.array([-1.0, 1, 1, 1, -1, 1, 1, 1, 1, 1, 1, 1])  # rotor 2 alone < 0

CASES = {
    "bsc_physical_clipping": ("bsc", "hover", {"actuators": "physical"}),
    "lqr_ideal_nonphysical": ("lqr", "hover", {"actuators": "ideal"}),
    "lqr_ideal_nonphysical_mirrored": ("lqr", "hover", {"actuators": "ideal",
                                                        "x0": X0_MIRRORED}),
    "smc_physical_weak_rotor": ("smc", "hover", {"actuators": "physical",
                                                 "rotor_effectiveness": (1.0, 0.8, 1.0, 1.0)}),
    "pid_ideal_weak_rotor": ("pid", "hover", {"actuators": "ideal",
                                              "rotor_effectiveness": (1.0, 1.0, 0.9, 1.0)}),
}


def main() -> None:
    write_reference(CASES, "tests/data/reference_metrics_mixer.json", x0=X0, duration=6.0)


if __name__ == "__main__":
    main()
