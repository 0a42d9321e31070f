"""The physics limit: releases of the die over the table in plain pybullet.

This program uses no qsrsim code.  It builds the world of
``scenes/die_table.toml`` by hand (ground plane, a 1.0 x 0.6 x 0.04 m top
at 0.73 m on four legs, static bodies with friction 1 and restitution 1 so
that the die's own values are in effect; a 4 cm die of 20 g, friction 0.6,
restitution 0.2), and releases the states it reads from a ``.npy`` file of
shape (n, 12) with the same physics and stopping rule as
``qsrsim.world.sim.Simulator.release``: 240 Hz, 10 solver iterations,
deterministic overlapping pairs; a start deeper than 1 mm inside something
is skipped; stop once the die stays under 5 mm/s and 0.05 rad/s for 0.1 s
(checked every 4 steps), or after 3 s.  ``--jobs`` processes share the
states in chunks of 25.  It prints the number of releases and of physics
steps, so a benchmark can check that both programs did the same work.

Run:  python benchmarks/bare_release.py STATES.npy [--jobs 2]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import sys

import numpy as np

TIME_STEP = 1.0 / 240.0
SOLVER_ITERATIONS = 10
MAX_STEPS = int(round(3.0 / TIME_STEP))
CHECK_EVERY = 4
REST_SPEED, REST_SPIN, REST_TIME = 0.005, 0.05, 0.1
CALM_CHECKS = max(1, math.ceil(REST_TIME / (TIME_STEP * CHECK_EVERY)))
PENETRATION = 1e-3
TABLE = [((0.5, 0.3, 0.02), (0.0, 0.0, 0.73))] + [
    ((0.02, 0.02, 0.355), (sx * 0.45, sy * 0.25, 0.355))
    for sx in (1, -1) for sy in (1, -1)]

_WORLD: dict = {}


def _quiet_pybullet():
    """pybullet prints a banner on import: send it to /dev/null."""
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    try:
        import pybullet
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)
    return pybullet


def build_world():
    pb = _quiet_pybullet()
    c = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=c)
    pb.setPhysicsEngineParameter(fixedTimeStep=TIME_STEP, numSolverIterations=SOLVER_ITERATIONS,
                                 numSubSteps=0, deterministicOverlappingPairs=1,
                                 physicsClientId=c)
    statics = [pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c),
                                  physicsClientId=c)]
    for half, pos in TABLE:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half,
                                      collisionFramePosition=pos, physicsClientId=c)
        statics.append(pb.createMultiBody(0, col, physicsClientId=c))
    for body in statics:
        pb.changeDynamics(body, -1, lateralFriction=1.0, restitution=1.0, physicsClientId=c)
    die = pb.createMultiBody(0.02, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.02] * 3,
                                                           physicsClientId=c),
                             basePosition=[0, 0, 10], physicsClientId=c)
    pb.changeDynamics(die, -1, lateralFriction=0.6, restitution=0.2, linearDamping=0.0,
                      angularDamping=0.0, physicsClientId=c)
    _WORLD.update(pb=pb, client=c, die=die)


def release(state) -> int:
    """Release one state; the number of physics steps it took."""
    pb, c, die = _WORLD["pb"], _WORLD["client"], _WORLD["die"]
    orn = pb.getQuaternionFromEuler(state[3:6].tolist())
    pb.resetBasePositionAndOrientation(die, state[0:3].tolist(), orn, physicsClientId=c)
    pb.resetBaseVelocity(die, state[6:9].tolist(), state[9:12].tolist(), physicsClientId=c)
    pb.performCollisionDetection(physicsClientId=c)
    if any(-p[8] > PENETRATION for p in pb.getContactPoints(bodyA=die, physicsClientId=c)):
        return 0
    steps = calm = 0
    while steps < MAX_STEPS:
        pb.stepSimulation(physicsClientId=c)
        steps += 1
        if steps % CHECK_EVERY == 0:
            lin, ang = pb.getBaseVelocity(die, physicsClientId=c)
            if (sum(v * v for v in lin) < REST_SPEED ** 2
                    and sum(w * w for w in ang) < REST_SPIN ** 2):
                calm += 1
                if calm >= CALM_CHECKS:
                    break
            else:
                calm = 0
    pb.getBasePositionAndOrientation(die, physicsClientId=c)   # the final pose, as read out
    return steps


def run_chunk(states) -> int:
    return sum(release(s) for s in states)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("states", help=".npy file of shape (n, 12), SI units")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    states = np.load(args.states)
    chunks = [states[i:i + 25] for i in range(0, len(states), 25)]
    with mp.get_context("fork").Pool(args.jobs, initializer=build_world) as pool:
        steps = sum(pool.imap(run_chunk, chunks))
    print(f"releases {len(states)} steps {steps}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
