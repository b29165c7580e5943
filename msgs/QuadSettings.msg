# Modulation and exposure of one quad (one exposure) of a RawFrame or CapturePlan.
version 2

float64 light_frequency_hz     # illumination modulation frequency [Hz]
float64 sensor_frequency_hz    # sensor demodulation frequency [Hz] (= light for homodyne)
float64 phase_rad              # sensor phase offset relative to the light [rad]
float32 amplitude              # relative DDS output amplitude [0, 1]
float32 exposure_s             # exposure (integration) time [s]
uint64 stamp_exposure_start_ns # CLOCK_MONOTONIC at exposure start (0 in a plan) [ns]
uint32 exposure_slot           # time slot of this exposure in the plan cycle (interference)
uint32 frequency_index         # which harmonic / frequency this quad measures (0..m)
uint32 phase_scheme            # in-exposure phase switching: 0 single, 1 harmonic cancellation, 2 arccos (seed 000 Sec. 4.1, Eq. 3)
uint32 phase_steps             # n sub-exposures of the phase scheme (1 for single)
