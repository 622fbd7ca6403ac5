"""Readers and writers: lab files (C3D, Nexus CSV) to :class:`pipeline.Trial`, manifest, atomic artifacts."""
