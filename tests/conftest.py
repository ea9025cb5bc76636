import os

from hypothesis import HealthCheck, settings

# CI runs a bounded number of examples; RETROGPU_LONG=1 runs the documented long campaign.
settings.register_profile("ci", max_examples=60, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("long", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile("long" if os.environ.get("RETROGPU_LONG") else "ci")
