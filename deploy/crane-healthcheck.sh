#!/bin/sh
# Container health check of a crane service started with `--health-file FILE`: healthy when FILE
# exists and was rewritten at most MAX_AGE_S seconds ago (the service rewrites it every second
# from its event loop, and only once its DDS participant and endpoints are up).
#
#   crane-healthcheck FILE [MAX_AGE_S]        (default 5)
set -eu
file="${1:?usage: crane-healthcheck FILE [MAX_AGE_S]}"
max_age_s="${2:-5}"
if [ ! -f "$file" ]; then
  echo "unhealthy: no $file (service not up yet, or stopped)"
  exit 1
fi
age_s=$(( $(date +%s) - $(stat -c %Y "$file") ))
if [ "$age_s" -gt "$max_age_s" ]; then
  echo "unhealthy: $file is $age_s s old (event loop stalled?)"
  exit 1
fi
echo "healthy: $file is $age_s s old"
