# cmake -DDAEMON=edgecarved -DSCDOC=scdoc -DTEMPLATE=page.scd.in -DOUTPUT=page.5 -P this
# Fills the KEYS section of edgecarved.yaml(5) from the daemon's schema and
# renders the page.
execute_process(COMMAND "${DAEMON}" --print-config-reference
                OUTPUT_VARIABLE keys RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR keys STREQUAL "")
  message(FATAL_ERROR "${DAEMON} --print-config-reference failed (${rc})")
endif()
file(READ "${TEMPLATE}" page)
string(REPLACE "%%CONFIG_KEYS%%\n" "${keys}" page "${page}")
file(WRITE "${OUTPUT}.scd" "${page}")
execute_process(COMMAND "${SCDOC}" INPUT_FILE "${OUTPUT}.scd" OUTPUT_FILE "${OUTPUT}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "scdoc failed on ${OUTPUT}.scd")
endif()
