"""The README's figure: the share of seeded runs that balance against sensor delay and
noise, for the ECP 505 (NMPC) and the cart-pole (LQR) with encoders, under each estimator.

Balanced: the run completes and every unactuated angle ends within 0.01 rad of upright.
Run from the repository: `python examples/python/sensing_balance.py docs/sensing-balance.png`.
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pendulab  # noqa: E402

DELAYS = [0.0, 0.002, 0.005, 0.01, 0.02]
COUNTS = [0.5, 1, 2, 4, 8]
COUNT = 2 * 3.141592653589793 / 4096
SEEDS = range(1, 11)
ESTIMATORS = ["difference", "kalman", "ekf"]
CASES = [("ecp505-encoders", "ECP 505, NMPC"), ("cart-pole-noisy", "cart-pole, LQR")]


LINEAR = {"ecp505-encoders": "s", "cart-pole-noisy": "x"}


def balanced(preset, estimator, delay, seed, counts=1):
    noise = [
        f"sensors.theta.noise={counts * COUNT!r}",
        f"sensors.{LINEAR[preset]}.noise={counts * 1e-5!r}",
    ]
    r = pendulab.run(
        preset,
        set=[f'estimator.kind="{estimator}"', f"sensors.delay={delay}", f"sensors.seed={seed}"] + noise,
        no_timing=True,
        record_every=1000,
    )
    s = r.summary
    x = s["final_state"]
    return s["status"] == "completed" and all(abs(x[i]) < 0.01 for i in range(2, len(x), 2))


def share(preset, est, delay, counts):
    return sum(balanced(preset, est, delay, s, counts) for s in SEEDS) / len(SEEDS)


def main(out):
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.2), sharey=True)
    for col, (preset, title) in enumerate(CASES):
        top, bottom = axes[0][col], axes[1][col]
        for est in ESTIMATORS:
            by_delay = [share(preset, est, d, 1) for d in DELAYS]
            top.plot([1e3 * d for d in DELAYS], by_delay, marker="o", label=est)
            by_noise = [share(preset, est, 0.002, c) for c in COUNTS]
            bottom.plot(COUNTS, by_noise, marker="o", label=est)
            print(preset, est, by_delay, by_noise, flush=True)
        top.set_title(f"{title}: 1 count of noise", fontsize=9)
        top.set_xlabel("sensor delay (ms)")
        bottom.set_title(f"{title}: 2 ms late", fontsize=9)
        bottom.set_xlabel("noise (encoder counts, standard deviation)")
        bottom.set_xscale("log", base=2)
        for ax in (top, bottom):
            ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
    for row in axes:
        row[0].set_ylabel("share of 10 seeds balanced")
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "sensing-balance.png")
