"""pedalboard_probe.py BUNDLE.vst3: time pedalboard's load, render 2 s of MIDI, unload; DPF's stderr shows which
host calls come in which order when the bundle is built with the tracing DPF (make_trace_dpf.py)."""
import sys, time, gc
t0 = time.time()
import pedalboard
t1 = time.time()
p = pedalboard.load_plugin(sys.argv[1])
t2 = time.time()
print(f"import {t1-t0:.2f}s load_plugin {t2-t1:.2f}s params={len(p.parameters)}", flush=True)
msgs = [([0x90, 60, 110], 0.1), ([0x80, 60, 0], 1.0)]
print("--- process 1", flush=True, file=sys.stderr)
a = p(msgs, duration=2.0, sample_rate=48000, num_channels=2, buffer_size=512)
print("--- process 2", flush=True, file=sys.stderr)
b = p(msgs, duration=2.0, sample_rate=48000, num_channels=2, buffer_size=512)
t3 = time.time()
print(f"render x2 {t3-t2:.2f}s peak={abs(a).max():.3f} same={bool((a == b).all())}", flush=True)
print("--- unload", flush=True, file=sys.stderr)
del p; gc.collect()
print("done", flush=True)
