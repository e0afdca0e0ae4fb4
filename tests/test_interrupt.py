"""Ctrl-C stops a run at a chunk boundary with a whole state; the progress bar in a notebook is one
output updated in place (no carriage-return lines in the saved notebook)."""
import os
import signal
import textwrap

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Simulation, Wall
from demlab.progress import RunInterrupted, StopOnInterrupt

from _signals import interrupt_when_ready


def _box(steps):
    return Scene(x=[[1.0, 3.0], [2.2, 4.0], [3.1, 3.2], [1.6, 5.5]], r=[0.5, 0.45, 0.4, 0.5],
                 contact=Contact(kn=1e5, restitution=0.6, kt=2e4, mu=0.4),
                 walls=[Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((4.5, 0), (-1, 0))],
                 run=Run(gravity=(0, -9.81), dt_factor=0.1, steps=steps, output_every=100, deterministic=True))


def test_keyboard_interrupt_in_a_callback_leaves_a_whole_state_that_goes_on_bit_for_bit():
    total = 3000
    with Simulation(_box(total)) as ref:
        ref.run()
        x_ref, v_ref = ref.state()["x"], ref.state()["v"]
    seen = []

    def stop_at_1200(sim):
        seen.append(sim.steps_done)
        if sim.steps_done == 1200:
            raise KeyboardInterrupt

    with Simulation(_box(total)) as sim:
        with pytest.raises(KeyboardInterrupt):
            sim.run(callback=stop_at_1200)
        assert sim.steps_done == 1200 and seen[-1] == 1200
        assert sim.t == pytest.approx(1200 * sim.dt, rel=1e-12)
        st = sim.state()
        assert np.all(np.isfinite(st["x"])) and len(sim.contacts()["pairs"]) >= 0
        sim.run(steps=total - sim.steps_done)
        assert sim.steps_done == total
        # the interrupted-and-resumed run is the uninterrupted one (deterministic mode)
        np.testing.assert_array_equal(sim.state()["x"], x_ref)
        np.testing.assert_array_equal(sim.state()["v"], v_ref)


CHILD = textwrap.dedent('''
    import sys, numpy as np
    from demlab import Contact, Run, Scene, Simulation, Wall
    from demlab.progress import RunInterrupted
    def box():
        return Scene(x=[[1.0, 3.0], [2.2, 4.0], [3.1, 3.2], [1.6, 5.5]], r=[0.5, 0.45, 0.4, 0.5],
                     contact=Contact(kn=1e5, restitution=0.6, kt=2e4, mu=0.4),
                     walls=[Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((4.5, 0), (-1, 0))],
                     run=Run(gravity=(0, -9.81), dt_factor=0.1, steps=50_000_000, output_every=500,
                             deterministic=True))
    said = []
    def ready(sim):
        if not said:
            said.append(1)
            print("ready", flush=True)
    sim = Simulation(box())
    try:
        sim.run(callback=ready)
        print("not interrupted", flush=True)
        sys.exit(3)
    except RunInterrupted as exc:
        k = sim.steps_done
        assert exc.steps_done == k and k % 500 == 0, (exc.steps_done, k)
        x_mid = sim.state()["x"]
        sim.run(steps=1000)
        x_end = sim.state()["x"]
    with Simulation(box()) as ref:
        ref.run(steps=k)
        same_mid = np.array_equal(ref.state()["x"], x_mid)
        ref.run(steps=1000)
        same_end = np.array_equal(ref.state()["x"], x_end)
    print("stopped", k, same_mid, same_end, flush=True)
''')


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a subprocess needs a POSIX system")
def test_sigint_to_a_running_process_stops_at_the_next_chunk(tmp_path):
    def ready(proc):          # "ready" after the first frame (Taichi's banner comes first)
        line = proc.stdout.readline()
        return line.strip() == "ready"

    returncode, out, err = interrupt_when_ready(["-c", CHILD], ready)
    assert returncode == 0, (out, err)
    words = out.split()
    assert words[0] == "stopped", out
    k = int(words[1])
    assert 0 < k < 50_000_000
    # the state at the interruption is the uninterrupted run's at that step, and goes on identically
    assert words[2:] == ["True", "True"], out


def test_a_second_ctrl_c_does_not_wait():
    # the handler before is Python's default, or SIG_IGN when the test runner was started as a
    # background job (a shell ignores SIGINT there): either way it is put back
    before = signal.getsignal(signal.SIGINT)
    with StopOnInterrupt() as stop:
        os.kill(os.getpid(), signal.SIGINT)
        assert stop.requested
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is before


def test_run_interrupted_is_a_keyboard_interrupt():
    exc = RunInterrupted(40, 0.5)
    assert isinstance(exc, KeyboardInterrupt) and "step 40" in str(exc)


def test_the_progress_bar_in_a_notebook_is_one_updating_output(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    code = textwrap.dedent('''
        import os
        os.environ["DEMLAB_PROGRESS"] = "1"
        import time
        from demlab.progress import Progress
        clock = [0.0]
        with Progress(1000, "demlab run", clock=lambda: clock[0]) as bar:
            for k in range(100):
                clock[0] += 1.0
                bar.update(10)
        print("after")
    ''')
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(code)]
    env_path = os.getcwd()
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": env_path}}).execute()
    outputs = nb.cells[0].outputs
    bars = [o for o in outputs if o.get("output_type") == "display_data"]
    assert len(bars) == 1, outputs          # one output, updated in place: not a line per redraw
    assert "100%" in bars[0]["data"]["text/plain"] and "1000/1000" in bars[0]["data"]["text/plain"]
    assert "<progress" in bars[0]["data"]["text/html"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "\r" not in text and "[#" not in text and text.strip() == "after"
