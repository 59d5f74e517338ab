# Writes a .cpp defining `const char* fmp::embedded::specSchemaText()` from a text file.
file(READ ${IN} text)
set(delim "FMPRAW")
file(WRITE ${OUT} "// Generated from ${IN} by cmake/EmbedText.cmake; do not edit.\nnamespace fmp::embedded {\nconst char* specSchemaText() { return R\"${delim}(${text})${delim}\"; }\n}  // namespace fmp::embedded\n")
