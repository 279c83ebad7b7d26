"""Many runs: batches and compare, the paper's experiment, the leaderboard, sweeps, tuning, stress."""
