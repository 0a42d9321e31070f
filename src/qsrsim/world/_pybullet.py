"""Import pybullet without its build-time banner on the terminal."""

from __future__ import annotations

import os
import sys


def _quiet_import():
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pybullet  # deferred: imported with its banner silenced
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
    return pybullet


pb = _quiet_import()


class Client:
    """Owner of one pybullet DIRECT client and a folder for mesh files.

    Subclasses build their world on ``self.client``; ``mesh_file`` writes a
    trimesh mesh as OBJ for pybullet, and ``drop_mesh_files`` removes those
    files once the world is built.  Close explicitly or use ``with``.
    """

    def __init__(self, prefix: str = "qsrsim-"):
        self._prefix = prefix
        self._tmp = None
        self._meshes = 0
        self.client = pb.connect(pb.DIRECT)

    def mesh_file(self, mesh) -> str:
        """Export ``mesh`` (trimesh) to an OBJ file of this client; its path.

        The folder is made on first use.  pybullet reads a mesh file when
        the shape is created, so a builder calls :meth:`drop_mesh_files`
        once its world is built: a worker process that is terminated (a
        pool's workers are, without running ``atexit``) leaves nothing
        behind in the temporary directory."""
        if self._tmp is None:
            import tempfile  # deferred: start-up time
            self._tmp = tempfile.TemporaryDirectory(prefix=self._prefix)
        self._meshes += 1
        path = os.path.join(self._tmp.name, f"m{self._meshes}.obj")
        mesh.export(path)
        return path

    def drop_mesh_files(self) -> None:
        """Remove the mesh files written so far (the shapes keep their data)."""
        tmp, self._tmp = getattr(self, "_tmp", None), None
        if tmp is not None:
            tmp.cleanup()

    def close(self) -> None:
        if getattr(self, "client", None) is not None:
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass
            self.client = None
        self.drop_mesh_files()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass
