"""Speed of pendulab from Python against the command line (best of five).

    cargo build --release && .venv/bin/pip install ./python && .venv/bin/python python/bench.py
"""
import time, subprocess, statistics, numpy as np, pendulab
import os, pathlib
P = os.environ.get("PENDULAB_BIN", str(pathlib.Path(__file__).resolve().parents[1] / "target" / "release" / "pendulab"))
def best(f, n=5):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter(); f(); ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)
# Built-in controller: 100 s run through Python vs the command line (whole process).
py = best(lambda: pendulab.run("ecp505-stabilize", duration=100, no_timing=True))
cl = best(lambda: subprocess.run([P, "run", "ecp505-stabilize", "--duration", "100", "--no-timing", "--out", "/tmp/speedcli"], check=True, capture_output=True))
print("builtin 100 s: python best %.1f ms median %.1f ms; cli process best %.1f ms median %.1f ms" % (py[0]*1e3, py[1]*1e3, cl[0]*1e3, cl[1]*1e3))
# A trivial Python controller, 10 s at 1 kHz (10,000 calls).
calls = [0]
def zero(t, x):
    calls[0] += 1
    return 0.0
tr = best(lambda: pendulab.run("ecp505-open-loop", duration=10, controller=zero, set=["initial.theta=0"]))
base = best(lambda: pendulab.run("ecp505-open-loop", duration=10, set=["initial.theta=0"]))
r = pendulab.run("ecp505-open-loop", duration=10, controller=zero, set=["initial.theta=0"])
print("trivial python controller 10 s:", r.summary["status"], r.summary["final_time"], "best %.1f ms median %.1f ms; same run built-in none %.1f ms" % (tr[0]*1e3, tr[1]*1e3, base[0]*1e3))
steps = round(r.summary["final_time"] / 0.001)
print("real-time factor %.0fx, overhead per call %.2f us" % (r.summary["final_time"] / tr[0], (tr[0] - base[0]) / steps * 1e6))
K = pendulab.lqr("ecp505-stabilize", set=["controller.kind=lqr"])
g = K["K"]; xf = K["x_f"]; uf = K["u_f"]
lq = best(lambda: pendulab.run("ecp505-stabilize", duration=10, set=["controller.kind=lqr"], controller=lambda t, x: uf - g @ (x - xf)))
print("numpy LQR controller 10 s: best %.1f ms (%.0fx real time)" % (lq[0]*1e3, 10/lq[0]))
sim = pendulab.Simulation("ecp505-stabilize")
t0 = time.perf_counter(); 
for _ in range(1000): sim.step()
print("Simulation.step() from Python: %.2f us per call" % ((time.perf_counter()-t0)/1000*1e6))
