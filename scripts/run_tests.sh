#!/usr/bin/env bash
# Runs every gtest and rostest registered with catkin, the cross-package rostests in test/, and
# the Python tests; gates on catkin_test_results and pytest; ends with "N passed, N failed".
set -uo pipefail
source "$(dirname "$0")/env.sh"
cd "${ROOT}"
RESULTS="${ROOT}/catkin_ws/build/test_results"
rm -rf "${RESULTS}"
mkdir -p "${RESULTS}/ppo_trainer" "${RESULTS}/integration"
status=0

echo "== catkin gtests and package rostests"
catkin_make -C catkin_ws --source src -DPYTHON_EXECUTABLE="${PYTHON}" -j"$(nproc)" run_tests \
  > "${ROOT}/catkin_ws/build/run_tests.log" 2>&1 || status=1
grep -E '^\[ *(RUN|OK|FAILED|PASSED) *\]|^\[ROSTEST\]|FAILURE|ERROR' "${ROOT}/catkin_ws/build/run_tests.log" | tail -200

echo "   (${SECONDS} s so far)"
echo "== integration rostests (test/)"
shopt -s nullglob
for t in "${ROOT}"/test/*.test; do
  name="$(basename "${t}" .test)"
  started=${SECONDS}
  # test/ is in no package, so rostest is told a name and directory for its results.
  if rostest --package=integration --pkgdir="${ROOT}/test" \
      --results-filename="integration_${name}.xml" --results-base-dir="${RESULTS}/integration" "${t}" \
      > "${RESULTS}/integration/${name}.log" 2>&1; then
    echo "-- rostest ${name}: $((SECONDS - started)) s"
  else
    status=1
    echo "-- rostest ${name}: FAILED after $((SECONDS - started)) s; its log's tail:"
    tail -40 "${RESULTS}/integration/${name}.log"
  fi
done

echo "   (${SECONDS} s so far)"
echo "== pytest"
# Python tests live beside each package's gtests as test_*.py (rostest nodes are named otherwise),
# and the cross-package ones in test/; their basenames must be unique (pytest's default prepend
# import mode).
mapfile -t pytest_dirs < <(find src test -path '*test/test_*.py' -printf '%h\n' | sort -u)
rc=5
if [ "${#pytest_dirs[@]}" -gt 0 ]; then
  "${PYTHON}" -m pytest -q -p no:cacheprovider --durations=12 "${pytest_dirs[@]}" \
    --junitxml="${RESULTS}/ppo_trainer/pytest.xml"
  rc=$?
fi
if [ "${rc}" -ne 0 ] && [ "${rc}" -ne 5 ]; then status=1; fi

echo "   (${SECONDS} s so far)"
echo "== summary"
summary="$(catkin_test_results --all "${RESULTS}" 2>&1)" || status=1
echo "${summary}" | grep -vE '^$' | tail -30
line="$(echo "${summary}" | grep -E '^Summary:' | tail -1)"
tests=$(echo "${line}" | sed -E 's/.* ([0-9]+) tests.*/\1/')
errors=$(echo "${line}" | sed -E 's/.* ([0-9]+) errors.*/\1/')
failures=$(echo "${line}" | sed -E 's/.* ([0-9]+) failures.*/\1/')
skipped=$(echo "${line}" | sed -E 's/.* ([0-9]+) skipped.*/\1/')
failed=$((errors + failures))
passed=$((tests - failed - skipped))
if [ "${status}" -ne 0 ] && [ "${failed}" -eq 0 ]; then failed=1; fi
echo "${passed} passed, ${failed} failed, ${skipped} skipped"
exit "${status}"
