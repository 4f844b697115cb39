"""SSP 1.0 System Structure Packages: export a run configuration as one, and run one made elsewhere.

    from orchestrator.ssp.package import export_ssp, read_ssp
    export_ssp("configs/runs/passive_iso_f.yaml", "passive.ssp")    # cosim export-ssp CONFIG OUT.ssp
    config, loaded = read_ssp("passive.ssp", ["experiment.stop=1"])  # cosim run passive.ssp
    read_ssp("unpacked/") or read_ssp("unpacked/SystemStructure.ssd")  # an SSD folder, a bare .ssd

    package.py  export_ssp and read_ssp (import them from here)
    model.py    the SSD as objects (system, components, connectors, connections, parameter
                bindings and values, units, default experiment, annotations)
    read.py     SSP archive -> objects, refusing what the model cannot hold
    write.py    objects -> SSD and SSV XML -> SSP archive
    convert.py  objects <-> run configuration
    fmu_check.py  the SSD's connectors and parameter units against the FMUs it runs

See docs/ssp.md for what is read, written and refused.
"""

from __future__ import annotations

from pathlib import Path

SSP_SUFFIX = ".ssp"
SSD_SUFFIX = ".ssd"


def is_ssp(path: str | Path) -> bool:
    """Whether `path` names an SSP to read: an .ssp archive, a .ssd file, or a folder (an unpacked
    SSP; `read_ssp` says so if it holds no SystemStructure.ssd)."""
    path = Path(path)
    return path.suffix.lower() in (SSP_SUFFIX, SSD_SUFFIX) or path.is_dir()
