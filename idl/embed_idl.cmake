# cmake -DOUT=file -DSOURCES="a.idl;b.idl" -P embed_idl.cmake: the IDL files as one self-contained text (their
# #include lines dropped, the included file first), in a C++ header, for the recorder's omgidl schemas.
set(text "")
foreach(source ${SOURCES})
  file(READ ${source} content)
  string(REGEX REPLACE "#include[^\n]*\n" "" content "${content}")
  string(APPEND text "${content}")
endforeach()
file(WRITE ${OUT}.tmp "#pragma once\n// Generated from idl/*.idl by idl/embed_idl.cmake: every type of the wire in one IDL text.\nnamespace swarm {\ninline constexpr const char* kIdlText = R\"IDL(${text})IDL\";\n}  // namespace swarm\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
file(REMOVE ${OUT}.tmp)
