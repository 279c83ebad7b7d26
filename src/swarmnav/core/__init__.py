"""The simulation core: the records, the world, one step and the run loop, and what a run leaves."""

from swarmnav.core import jitcache

# before any kernel of the package is defined (every one lives in core, sensors, metrics or
# controllers, which all come through here or call it): numba's cache keyed on the package's source
jitcache.install()
