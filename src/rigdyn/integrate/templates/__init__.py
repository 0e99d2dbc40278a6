"""Source templates of the compiled integrators, completed per system by ``rigdyn.core.codegen``."""
