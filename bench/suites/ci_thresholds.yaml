# Accuracy thresholds of bench_regression_test: the full run's values of the CI
# configurations plus a margin (bench/suites/make_ci_thresholds.py; docs/bench.md).
# Generated from build-bench/full (the full suite) at commit f42d05c. Never timings.
results:
  - {scene: fig11a_sparse, method: naive, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.5328, max_all_median_m: 0.5318, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: two_frequency, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.5074, max_all_median_m: 0.5074, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: two_dirac, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.117, max_all_median_m: 0.09963, min_all_within_5cm: 0.3023, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: mese, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.01357, max_all_median_m: 0.01148, min_all_within_5cm: 0.8961, min_valid_fraction: 0.9, max_cdf_error: 0.2325}
  - {scene: fig11a_sparse, method: pisarenko, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.02929, max_all_median_m: 0.01205, min_all_within_5cm: 0.8531, min_valid_fraction: 0.9, max_cdf_error: 0.2249}
  - {scene: fig11a_sparse, method: adaptive, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.008673, max_all_median_m: 0.007196, min_all_within_5cm: 0.9, min_valid_fraction: 0.9, max_cdf_error: 0.1282}
  - {scene: fig11a_sparse, method: naive, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.5301, max_all_median_m: 0.5295, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: two_frequency, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.5051, max_all_median_m: 0.5039, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: two_dirac, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.285, max_all_median_m: 0.2369, min_all_within_5cm: 0.1109, min_valid_fraction: 0.9}
  - {scene: fig11a_sparse, method: mese, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.05093, max_all_median_m: 0.03515, min_all_within_5cm: 0.7711, min_valid_fraction: 0.9, max_cdf_error: 0.4289}
  - {scene: fig11a_sparse, method: pisarenko, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.08263, max_all_median_m: 0.0366, min_all_within_5cm: 0.7398, min_valid_fraction: 0.9, max_cdf_error: 0.465}
  - {scene: fig11a_sparse, method: adaptive, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.03282, max_all_median_m: 0.02552, min_all_within_5cm: 0.8531, min_valid_fraction: 0.9, max_cdf_error: 0.375}
  - {scene: fig11b_emg, method: naive, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 1.056, max_all_median_m: 1.056, min_valid_fraction: 0.9}
  - {scene: fig11b_emg, method: two_dirac, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.05869, max_all_median_m: 0.05257, min_all_within_5cm: 0.6383, min_valid_fraction: 0.9}
  - {scene: fig11b_emg, method: mese, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.1851, max_all_median_m: 0.1845, min_valid_fraction: 0.9, max_cdf_error: 0.1968}
  - {scene: fig11b_emg, method: pisarenko, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.1861, max_all_median_m: 0.193, min_all_within_5cm: 0.01719, min_valid_fraction: 0.9, max_cdf_error: 0.3619}
  - {scene: fig11b_emg, method: adaptive, m: 4, base_frequency_hz: 23000000, snr_level: scene, max_all_mae_m: 0.1851, max_all_median_m: 0.1845, min_valid_fraction: 0.9, max_cdf_error: 0.1968}
  - {scene: fig11b_emg, method: naive, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 1.05, max_all_median_m: 1.051, min_valid_fraction: 0.9}
  - {scene: fig11b_emg, method: two_frequency, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.8789, max_all_median_m: 0.877, min_valid_fraction: 0.8727}
  - {scene: fig11b_emg, method: two_dirac, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.0916, max_all_median_m: 0.06489, min_all_within_5cm: 0.4664, min_valid_fraction: 0.9}
  - {scene: fig11b_emg, method: mese, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.2001, max_all_median_m: 0.1953, min_valid_fraction: 0.9, max_cdf_error: 0.2596}
  - {scene: fig11b_emg, method: pisarenko, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.2266, max_all_median_m: 0.2035, min_valid_fraction: 0.9, max_cdf_error: 0.3876}
  - {scene: fig11b_emg, method: adaptive, m: 4, base_frequency_hz: 23000000, snr_level: 20, max_all_mae_m: 0.2001, max_all_median_m: 0.1953, min_valid_fraction: 0.9, max_cdf_error: 0.2596}
stability:
  - {map: separation_snr, method: mese, m: 4, separation_m: 0.3, snr: 100, relative_strength: 0.5, min_success_rate: 0.275}
  - {map: separation_snr, method: pisarenko, m: 4, separation_m: 0.3, snr: 100, relative_strength: 0.5, min_success_rate: 0.2125, min_success_rate_both: 0.025}
  - {map: separation_snr, method: adaptive, m: 4, separation_m: 0.3, snr: 100, relative_strength: 0.5, min_success_rate: 0.275}
  - {map: separation_snr, method: two_dirac, m: 4, separation_m: 1, snr: 100, relative_strength: 0.5, min_success_rate: 0.04062}
  - {map: separation_snr, method: mese, m: 4, separation_m: 1, snr: 100, relative_strength: 0.5, min_success_rate: 0.8844}
  - {map: separation_snr, method: pisarenko, m: 4, separation_m: 1, snr: 100, relative_strength: 0.5, min_success_rate: 0.775, min_success_rate_both: 0.5719}
  - {map: separation_snr, method: adaptive, m: 4, separation_m: 1, snr: 100, relative_strength: 0.5, min_success_rate: 0.9}
  - {map: strength_separation, method: mese, m: 4, separation_m: 0.3, snr: 100, relative_strength: 1, min_success_rate: 0.2594}
  - {map: strength_separation, method: pisarenko, m: 4, separation_m: 0.3, snr: 100, relative_strength: 1, min_success_rate: 0.1656, min_success_rate_both: 0.1187}
  - {map: strength_separation, method: adaptive, m: 4, separation_m: 0.3, snr: 100, relative_strength: 1, min_success_rate: 0.2594}
  - {map: strength_separation, method: two_dirac, m: 4, separation_m: 1, snr: 100, relative_strength: 1, min_success_rate: 0.0875}
  - {map: strength_separation, method: mese, m: 4, separation_m: 1, snr: 100, relative_strength: 1, min_success_rate: 0.8844}
  - {map: strength_separation, method: pisarenko, m: 4, separation_m: 1, snr: 100, relative_strength: 1, min_success_rate: 0.775, min_success_rate_both: 0.7594}
  - {map: strength_separation, method: adaptive, m: 4, separation_m: 1, snr: 100, relative_strength: 1, min_success_rate: 0.9}
