#!/usr/bin/env bash
# pip install into a virtual environment, tried up to three times.
#
#   scripts/pip-install.sh VENV PACKAGE...
#
# A registry's download can arrive damaged (a 100 MB wheel whose sha256 is not the index's: pip
# refuses it, rightly, and does not retry it itself). A second download is then the fix; a
# package that truly does not match fails all three tries and the last error stands.
set -euo pipefail
venv="$1"
shift
for try in 1 2 3; do
    if "$venv/bin/pip" install -q --no-cache-dir "$@"; then
        exit 0
    fi
    if [ "$try" -lt 3 ]; then
        echo "pip install failed (try $try of 3); trying again" >&2
        sleep $((try * 5))
    fi
done
exit 1
