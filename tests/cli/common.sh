# Sourced by the CLI tests that stop at the first failure: strict mode, a line naming the command
# that failed (a bare `set -e` exit prints nothing, which once left a CI failure unexplained), the
# source tree, and the system Python that has h5py.
set -eEuo pipefail
trap 'rc=$?; [[ $- != *e* ]] || echo "${0##*/}: line $LINENO: exit $rc from: $BASH_COMMAND" >&2' ERR
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
py=/usr/bin/python3
