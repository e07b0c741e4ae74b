"""Many runs: the process pool and the speed-robustness grid on the full-nonlinear aircraft."""
