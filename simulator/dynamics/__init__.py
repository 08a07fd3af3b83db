"""The coupled engine-bearing dynamics: parameter-vector layout, right-hand side and
Jacobian, the compiled RODAS3 integrator, the cycle driver ``simulate`` and the SciPy
Radau reference."""
