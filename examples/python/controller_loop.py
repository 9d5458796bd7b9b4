"""A compositional controller step by step, as a robot loop runs it.

Without an argument, first learns three rhythms from one sine drive (the user's own targets, as numpy
arrays) with the incremental learner, one task after another, and saves the controller; with a
controller.json (from `compctl fit` or `compctl snake`, or this script), loads it instead. Then runs
every task step by step and checks that the loop gives the same bits as the whole-sequence response.
    PYTHONPATH=build/python /usr/bin/python3 examples/python/controller_loop.py [controller.json]
"""
import sys

import numpy as np

import compctl

T = 100
phase = np.arange(T) * 2 * np.pi / 50
drive = np.sin(phase)[:, None]  # one input, one row per time step
shifted, doubled = 0.8 * np.sin(phase + 0.5), 0.5 * np.sin(2 * phase)
targets = {"shifted": shifted, "doubled": doubled, "sum": 0.5 * (shifted + doubled)}

if len(sys.argv) > 1:
    controller = compctl.Controller.load(sys.argv[1])
    print(f"loaded {sys.argv[1]}: {controller}")
else:
    controller = compctl.Controller(tau=4.0)
    results = controller.learn([drive] * 3, list(targets.values()), names=list(targets), seed=1, threads=2,
                               max_epochs=3000, threshold=0.9)
    for r in results:
        print(f"learnt {r['name']:<8} error {r['error']:.3f} after {r['epochs']} generations, "
              f"gating row {np.round(r['gating_weights'], 3)}")
    controller.save("python_rhythms_controller.json")
    print("saved python_rhythms_controller.json")
    controller = compctl.Controller.load("python_rhythms_controller.json")

print("gating table:\n", np.round(controller.gating_table, 3))
same_bits = True
for k, name in enumerate(controller.task_names):
    controller.reset(k)
    if controller.input_size == 1:
        inputs = drive
    else:  # a table controller (the snake's) has no inputs: one step gives its table
        inputs = np.zeros((T, controller.input_size))
    outputs = np.array([controller.step(x) for x in inputs])  # the robot loop: one step per tick
    whole = controller.respond(k, inputs) if controller.input_size else controller.respond(k, steps=T)
    same_bits = same_bits and np.array_equal(outputs, whole)
    line = f"task {k} {name:<10} first outputs {np.round(outputs[:4, 0], 3)}"
    if name in targets:
        line += f"  squared error to its target {np.sum((outputs[:, 0] - targets[name]) ** 2):.3f}"
    print(line)
print("step by step = whole response, bit for bit:", same_bits)
sys.exit(0 if same_bits else 1)
