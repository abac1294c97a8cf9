# End-to-end test of the spam-run command line (run by CTest with cmake -P).
# Inputs: SPAM_RUN (the executable), SOURCE (the source tree), OUT (a scratch directory).
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

# expect("<if() condition>" "<message>"): fails the test with the message unless the condition holds.
function(expect condition message)
  cmake_language(EVAL CODE "if(NOT (${condition}))\n message(FATAL_ERROR [==[${message}]==])\nendif()")
endfunction()

# 1. The README's run: every output file is written.
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain --set integrator.dt=0.04 -o ${OUT}/run
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("rc EQUAL 0" "spam-run failed (${rc}): ${err}")
foreach(f particles.pvd thermo.csv run.json frames/particles_000000.vtp frames/particles_000008.vtp)
  expect("EXISTS ${OUT}/run/${f}" "missing output ${f}")
endforeach()
file(READ ${OUT}/run/run.json json)
string(JSON exit GET "${json}" exit)
string(JSON steps GET "${json}" steps)
expect("exit STREQUAL completed" "run.json exit is ${exit}")
expect("steps EQUAL 2560" "run.json steps is ${steps}")
# run.json's energy record against thermo.csv, recomputed: the first and last totals, and the
# largest |E - E0| / scale over the rows, the scale the largest of |E0| and the kinetic energies
# so far (the printed rows carry 10 digits or more: 1e-8 relative).
find_program(PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PYTHON)
  execute_process(COMMAND ${PYTHON} -c "
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
e = [float(r['total_energy']) for r in rows]
k = [float(r['kinetic_energy']) for r in rows]
scale, drift = 0.0, 0.0
for ei, ki in zip(e, k):
    scale = max(scale, abs(e[0]), abs(ki))
    drift = max(drift, abs(ei - e[0]) / scale)
j = json.load(open(sys.argv[2]))['energy']
close = lambda a, b: abs(a - b) <= 1e-8 * max(abs(a), abs(b), 1e-300)
ok = close(j['initial_total'], e[0]) and close(j['final_total'], e[-1]) and close(j['max_relative_drift'], drift) and drift > 0
print(j, e[0], e[-1], drift)
sys.exit(0 if ok else 1)" ${OUT}/run/thermo.csv ${OUT}/run/run.json RESULT_VARIABLE rc OUTPUT_VARIABLE py)
  expect("rc EQUAL 0" "run.json's energy record disagrees with thermo.csv: ${py}")
endif()

# 1b. A stage's own dt (stages.K.dt) overrides the integrator's: twice the step, half the steps,
#     to the same time.
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain --set integrator.dt=0.04 --set stages.0.dt=0.08 -q -o ${OUT}/stage-dt
                RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 0" "spam-run with a stage dt failed (${rc}): ${err}")
file(READ ${OUT}/stage-dt/run.json json)
string(JSON steps GET "${json}" steps)
string(JSON time GET "${json}" time)
expect("steps EQUAL 1280" "a stage dt of 0.08: run.json steps is ${steps}, expected 1280")
expect("time MATCHES \"^102\\\\.(4|39999)\"" "a stage dt of 0.08: run.json time is ${time}, expected 102.4 (to round-off)")

# 2. --check accepts the shipped cases and refuses a typo, naming file:line and the key.
foreach(c case.toml periodic.toml)
  execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain/${c} --check RESULT_VARIABLE rc ERROR_VARIABLE err)
  expect("rc EQUAL 0" "--check refused ${c}: ${err}")
endforeach()
file(READ ${SOURCE}/cases/harmonic-chain/case.toml text)
string(REPLACE "[integrator]" "[integrater]" text "${text}")
file(WRITE ${OUT}/typo/case.toml "${text}")
execute_process(COMMAND ${SPAM_RUN} ${OUT}/typo --check RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "a typo was not refused (rc ${rc})")
expect("err MATCHES \"case.toml:[0-9]+: integrater: unknown key \\\\(did you mean `integrator`\\\\?\\\\)\"" "unclear message: ${err}")

# 3. A bad --set is refused before anything is written.
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain --set integrator.dt=-1 -o ${OUT}/bad
                RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "a negative dt was not refused (rc ${rc})")
expect("err MATCHES \"--set integrator.dt=-1: integrator.dt: expected a number > 0\"" "unclear message: ${err}")
expect("NOT EXISTS ${OUT}/bad" "a refused run left an output directory")

# 4. Every file of the bad-input corpus is refused (exit status 2) and leaves no output behind.
file(GLOB bad_cases ${SOURCE}/tests/bad-cases/*.toml)
list(LENGTH bad_cases count)
expect("count GREATER_EQUAL 40" "the bad-input corpus has only ${count} files")
foreach(bad ${bad_cases})
  get_filename_component(name ${bad} NAME_WE)
  execute_process(COMMAND ${SPAM_RUN} ${bad} -q -o ${OUT}/bad/${name} RESULT_VARIABLE rc ERROR_VARIABLE err)
  expect("rc EQUAL 2" "${name}: exit status ${rc}, expected 2: ${err}")
  expect("NOT EXISTS ${OUT}/bad/${name}" "${name}: a refused case left an output directory")
endforeach()

# 5. Output safety: another case's output, or a directory spam-run did not make, is not
#    overwritten without --force.
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain/periodic.toml -q -o ${OUT}/run RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "overwrote another case's output (rc ${rc})")
expect("err MATCHES \"holds the output of case .harmonic-chain.\"" "unclear message: ${err}")
file(MAKE_DIRECTORY ${OUT}/mine)
file(WRITE ${OUT}/mine/notes.txt "precious")
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain -q -o ${OUT}/mine RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "wrote into a directory spam-run did not make (rc ${rc})")
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain -q -o ${OUT}/run RESULT_VARIABLE rc)
expect("rc EQUAL 0" "refused to rerun the same case into its own output (rc ${rc})")
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain -q --force -o ${OUT}/mine RESULT_VARIABLE rc)
expect("rc EQUAL 0" "--force did not write (rc ${rc})")
expect("EXISTS ${OUT}/mine/notes.txt" "--force removed files it did not write")

# 6. Bad options are usage errors (exit status 2), as is a case together with --restart.
execute_process(COMMAND ${SPAM_RUN} --no-such-option RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "an unknown option: exit status ${rc}")
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain --restart ${OUT}/run RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "a case with --restart: exit status ${rc}")
# A grid of domains that is not counts joined by x, or not one domain for the one process.
foreach(g 2x x2 2xx2 0x2 2y2)
  execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain -q -o ${OUT}/grid --grid ${g} RESULT_VARIABLE rc ERROR_VARIABLE err)
  expect("rc EQUAL 2" "--grid ${g}: exit status ${rc}")
  string(FIND "${err}" "give positive counts joined by x" at)
  expect("NOT at EQUAL -1" "--grid ${g}: no message saying what a grid is: ${err}")
endforeach()
execute_process(COMMAND ${SPAM_RUN} ${SOURCE}/cases/harmonic-chain -q -o ${OUT}/grid --grid 2x1 RESULT_VARIABLE rc ERROR_VARIABLE err)
expect("rc EQUAL 2" "--grid 2x1 in one process: exit status ${rc}")
string(FIND "${err}" "--grid 2x1 makes 2 domains, not one for each of the 1 ranks" at)
expect("NOT at EQUAL -1" "--grid 2x1 in one process: ${err}")
