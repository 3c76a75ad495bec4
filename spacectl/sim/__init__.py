"""The sampled-data closed loop: the loop itself, the integrators, disturbances (Eq. 42), quintic references,
run limits, the RMS indicators (Eq. 43) and the run's result.
"""
