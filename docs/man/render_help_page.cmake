# cmake -DPROGRAM=path -DNAME=edgecarve-sim -DSUMMARY="..." -DVERSION=x -DOUTPUT=page.1 -DSCDOC=scdoc -P this
# A section 1 page whose body is the program's own --help, so it says what
# the installed program accepts.
execute_process(COMMAND "${PROGRAM}" --help OUTPUT_VARIABLE help ERROR_VARIABLE help
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR help STREQUAL "")
  message(FATAL_ERROR "${PROGRAM} --help failed (${rc})")
endif()
file(WRITE "${OUTPUT}.scd" "${NAME}(1) \"edgecarve ${VERSION}\"\n\n# NAME\n\n${NAME} - ${SUMMARY}\n\n"
     "# DESCRIPTION\n\nThe options are those of *${NAME} --help*:\n\n```\n${help}```\n\n"
     "# SEE ALSO\n\n*edgecarved*(8), *edgecarvectl*(1)\n")
execute_process(COMMAND "${SCDOC}" INPUT_FILE "${OUTPUT}.scd" OUTPUT_FILE "${OUTPUT}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "scdoc failed on ${OUTPUT}.scd")
endif()
