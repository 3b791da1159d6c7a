import os
import tempfile

# Design families are cached on disk by config hash: tests use a fresh cache of their own,
# so a stale family from another checkout can never stand in for a design.
os.environ["MRTRACK_CACHE"] = tempfile.mkdtemp(prefix="mrtrack-test-cache-")
