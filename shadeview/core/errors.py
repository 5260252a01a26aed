"""The one exception family shadeview raises for bad input or a missing GL.

Every message is a single line that names the file, key or argument at fault,
so the command line can print it as is and exit with code 2.
"""


class ShadeviewError(Exception):
    """Base of every error shadeview reports to its users."""


class MeshError(ShadeviewError):
    """A mesh file that cannot be read or holds no usable triangles."""


class SceneError(ShadeviewError):
    """A scene file, or a scene built in Python, that fails validation."""


class BackendError(ShadeviewError):
    """No OpenGL context could be made with the requested backend."""


class ShaderError(ShadeviewError):
    """A GLSL file that cannot be assembled or compiled, or a misused uniform."""


class Terminated(BaseException):
    """A SIGTERM, raised where a Ctrl-C raises KeyboardInterrupt (``shadeview.cli`` installs the handler), so a
    run ends through its ``finally`` clauses (temporary files removed, the GL released) and the command exits
    128 + 15 with one line. A BaseException, as KeyboardInterrupt is: no ``except Exception`` swallows it."""

    def __init__(self, signum: int = 15):
        super().__init__(signum)
        self.signum = signum


class ShadeviewWarning(UserWarning):
    """Something a file asks for that is missing but not fatal (a picture, a material library):
    the render goes on without it, and the command line prints the warning as one line."""


# The messages already given in this process. Python's own once-per-place filter forgets them whenever any
# code enters ``warnings.catch_warnings`` (reading a picture does), so a file read twice in one run (its parts,
# then its cameras for --camera) would say the same thing twice. A message names its file, so this is once
# per file and thing said.
_GIVEN: set[str] = set()


def warn(message: str) -> None:
    """Warn once per process of ``message`` (a ShadeviewWarning); the same words again say nothing."""
    import warnings

    if message in _GIVEN:
        return
    _GIVEN.add(message)
    warnings.warn(message, ShadeviewWarning, stacklevel=3)


def forget_warnings() -> None:
    """Let every message warn again: a new run in the same process (each test is one)."""
    _GIVEN.clear()
