# The dataset workflow (workflows/Snakefile): test_workflow.py runs snakemake on meshes it makes in
# a temporary folder, with the executables of this build. Debian's /usr/bin/python3 runs it (the
# interpreter snakemake is installed for); a case says SKIPPED (exit 77) without snakemake.
# Not registered in sanitizer builds (MESHSAL_SANITIZE): the workflow adds nothing there that the
# executables' own tests do not cover, and the instrumented stages make it several times slower.
if(NOT MESHSAL_BUILD_APPS)
  return()
endif()
if(MESHSAL_SANITIZE)
  message(STATUS "workflow tests: not registered in a sanitizer build (MESHSAL_SANITIZE=${MESHSAL_SANITIZE})")
  return()
endif()
find_program(MESHSAL_WORKFLOW_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MESHSAL_WORKFLOW_PYTHON)
  find_program(MESHSAL_WORKFLOW_PYTHON NAMES python3)
endif()
if(NOT MESHSAL_WORKFLOW_PYTHON)
  message(STATUS "workflow tests: no python3, not registered")
  return()
endif()

# names with spaces, like the Catch tests' (the top level asks for CMake 3.18, before CMP0110)
if(POLICY CMP0110)
  cmake_policy(SET CMP0110 NEW)
endif()
set(_script ${CMAKE_CURRENT_SOURCE_DIR}/test_workflow.py)
foreach(_case IN ITEMS run broken stop names slurm)
  if(_case STREQUAL "run")
    set(_title "three meshes: outputs, saliency.txt as meshsal writes it, no-op rerun, option changes rerun the later stages")
  elseif(_case STREQUAL "broken")
    set(_title "a broken mesh is reported, the others finish, summary.csv marks it")
  elseif(_case STREQUAL "stop")
    set(_title "without keep-going a failure stops the run, the next run makes the rest")
  elseif(_case STREQUAL "names")
    set(_title "mesh names: subfolders, same stem, hidden and output folders")
  else()
    set(_title "the Slurm profile: dry-run, and a run through a fake sbatch")
  endif()
  add_test(NAME "workflow: ${_title}"
           COMMAND ${MESHSAL_WORKFLOW_PYTHON} ${_script} ${_case} --source ${PROJECT_SOURCE_DIR}
                   --bin ${PROJECT_BINARY_DIR}/apps)
  set_tests_properties("workflow: ${_title}" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 PROCESSORS 2
                       LABELS workflow)
endforeach()
