# Hand-written stubs of the C++ extension. Public API lives in the sensorplan package.
__version__: str
with_openmp: bool
