"""``bigend/BearingWear-v0``, kept unchanged for the code and results that use it.

v0 steps a 1-hour interval at the paper's severe-wear coefficient by forward Euler, with
a linear RUL; ``bigend/BearingWear-v1`` (:mod:`envs.bearing_wear`) replaces it (service
hours, a layered shell, exact within-step integration, stochastic wear, honest RUL).
"""
