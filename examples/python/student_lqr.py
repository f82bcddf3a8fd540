"""Homework: write an LQR in numpy for the cart-pole and compare it with pendulab's LQR
and the NMPC, on the same simulation the app uses.

    pip install ./python matplotlib
    python examples/python/student_lqr.py          # writes student_lqr.png
"""

import sys

import numpy as np

import pendulab

PRESET = "cart-pole-stabilize"
START = ["initial.theta=0.15"]


def care(A, B, Q, R):
    """The stabilising solution of A'P + PA - P B R^-1 B' P + Q = 0 from the Hamiltonian's
    stable invariant subspace."""
    n = A.shape[0]
    Rinv = np.linalg.inv(R)
    H = np.block([[A, -B @ Rinv @ B.T], [-Q, -A.T]])
    w, V = np.linalg.eig(H)
    stable = V[:, w.real < 0]
    U1, U2 = stable[:n], stable[n:]
    return np.real(U2 @ np.linalg.inv(U1))


def student_lqr(preset, sets):
    # The upright at rest, linearised exactly by pendulab's model (dual numbers).
    model = pendulab.model(preset, set=sets, which="controller")
    x_f = np.zeros(2 * model.dof)
    A, B = model.linearize(x_f, 0.0)
    # The same weights pendulab's LQR uses, so the two can be compared.
    w = pendulab.lqr(preset, set=sets + ["controller.kind=lqr"])
    Q, R = np.diag(w["Q"]), np.array([[w["R"]]])
    P = care(A, B, Q, R)
    K = (np.linalg.inv(R) @ B.T @ P).ravel()

    def controller(t, x):
        return float(-K @ (x - x_f))

    return K, controller


def main(out="student_lqr.png"):
    K, mine = student_lqr(PRESET, START)
    theirs = pendulab.lqr(PRESET, set=START + ["controller.kind=lqr"])["K"]
    print("student K  :", np.array2string(K, precision=4))
    print("pendulab K :", np.array2string(theirs, precision=4))
    runs = {
        "student LQR (numpy)": pendulab.run(PRESET, set=START + ["controller.kind=lqr"], duration=10, controller=mine),
        "pendulab LQR": pendulab.run(PRESET, set=START + ["controller.kind=lqr"], duration=10),
        "NMPC (np = 2, tau_c = 1.3 s)": pendulab.run(PRESET, set=START, duration=10),
    }
    for name, r in runs.items():
        s = r.summary
        print(f"{name:30s} {s['status']}, settled at {s['settling_time']} s, max |F| = {s['max_abs_force']:.2f} N")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for name, r in runs.items():
        tr = r.trajectory
        ax[0].plot(tr["t"], tr["theta"], label=name)
        ax[1].plot(tr["t"], tr["x"], label=name)
        ax[2].plot(tr["t"], tr["force"], label=name)
    ax[0].set_ylabel("theta (rad)")
    ax[1].set_ylabel("x (m)")
    ax[2].set_ylabel("F (N)")
    ax[2].set_xlabel("t (s)")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print("wrote", out)
    return K, theirs, runs


if __name__ == "__main__":
    main(*sys.argv[1:])
