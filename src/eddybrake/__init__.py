"""The Eddy Brake physics core: plain-Python models of the two papers (see ``docs/``).

Shipped inside every FMU (``resources/eddybrake/``) and run on a bare CPython."""


class PackagePath(list):
    """A package's ``__path__`` (``__path__ = PackagePath(__name__, __path__)``): its own folders,
    then the folder of the same name in every other ``sys.path`` entry (searched only when a
    module of the package is imported for the first time).  Used by ``eddybrake`` and
    ``fmu_common``.

    All pythonfmu FMUs of a process share the first copy of these packages imported, from the
    first FMU's ``resources/`` folder; a host may delete that folder while the process goes on
    (``fmpy.simulate_fmu`` removes its extraction after the run).  A module of the package that
    no FMU had imported yet would then not be found and the next FMU would fail to
    instantiate; with this path it is taken from the next copy on ``sys.path`` (every FMU puts
    its ``resources/`` there), the same code of the same build.
    """

    def __init__(self, name: str, folders):
        super().__init__(folders)
        self.name = name

    def __iter__(self):
        import os
        import sys
        seen = set()
        for folder in list.__iter__(self):
            if os.path.isdir(folder):
                seen.add(os.path.realpath(folder))
                yield folder
        for entry in list(sys.path):
            folder = os.path.join(entry or ".", self.name)
            real = os.path.realpath(folder)
            if real not in seen and os.path.isfile(os.path.join(folder, "__init__.py")):
                seen.add(real)
                yield folder


__path__ = PackagePath(__name__, __path__)  # noqa: F821 (set by the import system)
