# edgecarve-foxglove's encoding, framing and options (tools/foxglove), when built.
if(TARGET edgecarve_foxglove)
  edgecarve_add_test(NAME tools/foxglove SRCS foxglove_encoding_test.cc LINK edgecarve_foxglove)
endif()
