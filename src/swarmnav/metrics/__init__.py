"""What a run measures, folded every step, and the formed-and-flying window of a run."""

from swarmnav.core import jitcache

jitcache.install()  # before this package's kernels are defined (swarmnav.core.jitcache)
