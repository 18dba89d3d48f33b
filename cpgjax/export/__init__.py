"""Export CPG networks to firmware (C header, C99 update, Arduino sketch) and check
what was exported on the host, with avr-gcc and in simavr. Imports neither MJX nor
MuJoCo."""

from cpgjax.errors import ExportError
from cpgjax.export.exporter import ExportResult, ServoMap, export, load_manifest, params_hash

__all__ = ["ExportError", "ExportResult", "ServoMap", "export", "load_manifest", "params_hash"]
