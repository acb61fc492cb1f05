"""The report of a retime: ``report.json`` (:mod:`.document`) and ``report.txt``
(:mod:`.text`, with the paper's Table II)."""

from .document import report_dict, report_json
from .text import report_text

__all__ = ["report_dict", "report_json", "report_text"]
