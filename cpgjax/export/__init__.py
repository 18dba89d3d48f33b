"""Export CPG networks to firmware (C header, C99 update, Arduino sketch) and check
what was exported on the host, with avr-gcc and in simavr. Never imports MJX; MuJoCo's
C library only to read a robot's joint ranges (export with ``robot``)."""

from cpgjax.errors import ExportError
from cpgjax.export.exporter import ExportResult, export, load_manifest, params_hash
from cpgjax.export.servos import Mounting, Servo, load_mounting

__all__ = ["ExportError", "ExportResult", "Mounting", "Servo", "export", "load_manifest", "load_mounting", "params_hash"]
