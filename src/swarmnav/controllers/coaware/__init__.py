"""``coaware``: the paper's method (Algorithm 1's switch in :mod:`.decision`, Algorithm 4's course in
:mod:`.course`, the last rules in :mod:`.guards`, the scan read in
:mod:`swarmnav.controllers.shared.edges`, the parameters in :mod:`.params`), and
``coaware-literal``, its rules as the paper writes them."""

from swarmnav.controllers.coaware.decision import Coaware, CoawareLiteral

__all__ = ["Coaware", "CoawareLiteral"]
