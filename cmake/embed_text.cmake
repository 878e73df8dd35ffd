# Turns a text file into a C++ header holding it as a raw string literal named NAME
# (default kDefaultSceneYaml).
if(NOT DEFINED NAME)
  set(NAME kDefaultSceneYaml)
endif()
file(READ ${INPUT} content)
file(WRITE ${OUTPUT} "// Generated from ${INPUT}; do not edit.\n#pragma once\ninline constexpr const char* ${NAME} = R\"clothloop_text(${content})clothloop_text\";\n")
