"""Generate the motion library of this folder: 24 Panda pick-and-place style motions.

Each motion is a rest-to-rest move (degree-9 timing law) between two random poses near the
Panda's ready pose, sampled at 201 points and written as ``motion_NN.csv`` with a header
``t,panda_joint1,...,panda_joint7`` (positions in degrees, the units of ``../panda.toml``).
Durations are drawn between 0.4 and 1.5 s, so that some motions are too fast for the
limits as given and must slow down. Run from anywhere: ``python make_library.py``.
"""

from pathlib import Path

import numpy as np

from dynscale import RestToRest

READY = np.array([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])  # deg
SPREAD = np.array([25.0, 15.0, 20.0, 15.0, 25.0, 15.0, 25.0])  # deg, half-width per joint
NAMES = [f"panda_joint{i}" for i in range(1, 8)]
MOTIONS = 24
SAMPLES = 201


def main(folder: Path = Path(__file__).parent, seed: int = 11) -> list[Path]:
    rng = np.random.default_rng(seed)
    files = []
    for k in range(MOTIONS):
        q0, qf = (READY + SPREAD * rng.uniform(-1.0, 1.0, 7) for _ in range(2))
        duration = float(np.round(rng.uniform(0.4, 1.5), 2))
        t = np.linspace(0.0, duration, SAMPLES)
        q = RestToRest(q0, qf, duration).derivatives(t)[0]
        path = folder / f"motion_{k:02d}.csv"
        np.savetxt(
            path,
            np.column_stack([t, q]),
            delimiter=",",
            fmt="%.15g",
            header="t," + ",".join(NAMES),
            comments="",
        )
        files.append(path)
    return files


if __name__ == "__main__":
    print(f"wrote {len(main())} motions")
