"""No scene value kills the interpreter: the library's checks raise ValueError, and a panic inside
the library becomes a RuntimeError, never a BaseException (docs/python.md §7.1). Each case runs in a
child process, so a crash of the physics is seen as a crash and not taken for the test's own."""

import subprocess
import sys

import pytest

SCRIPT = """
import activepi
try:
    env = activepi.BattingEnv(scene={{{key!r}: {value!r}}})
    env.reset(seed=1)
    for a in [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]:
        env.step(a)
    print("ran")
except Exception as e:
    print(type(e).__name__, e)
"""

#: Physically absurd values that once reached ODE and aborted the interpreter (exit 134), or
#: panicked (the time step); the library's physical ranges refuse them (docs/batting-scene.md §3.1).
ABSURD = [("link1.mass", 1e300), ("world.gravity", 1e300), ("step.dt", 1e300), ("ball.mass", 1e-300), ("link2.length", 1e300)]


def outcome(key, value):
    done = subprocess.run([sys.executable, "-c", SCRIPT.format(key=key, value=value)], capture_output=True, text=True, timeout=300)
    return done.returncode, done.stdout.strip(), done.stderr


@pytest.mark.parametrize("key, value", ABSURD)
def test_a_physically_absurd_scene_value_raises_value_error_naming_it(key, value):
    code, out, err = outcome(key, value)
    assert code == 0, f"the interpreter died ({code}): {err[-500:]}"
    assert out.startswith("ValueError") and key in out and "allowed" in out, out


@pytest.mark.parametrize("key, value", ABSURD)
def test_no_scene_value_kills_the_interpreter(key, value):
    code, out, err = outcome(key, value)
    assert code == 0, f"the interpreter died ({code}): {err[-500:]}"
    assert out == "ran" or out.split()[0] in ("ValueError", "RuntimeError"), out


def test_a_panic_of_the_library_is_a_runtime_error_that_except_exception_catches():
    # A time step of 1e300 s once made the library panic (pyo3's PanicException, a BaseException);
    # the library's ranges refuse it as a ValueError now, and a panic would be a RuntimeError.
    code, out, err = outcome("step.dt", 1e300)
    assert code == 0, err[-500:]
    kind = out.split()[0]
    assert kind in ("RuntimeError", "ValueError"), out
    if kind == "RuntimeError":
        assert "internal error of the activepi library" in out and "BattingEnv" in out, out
