# libFuzzer targets (configure with CXX=clang++-14 -DREVREPLAY_FUZZ=ON; scripts/fuzz.sh).
foreach(t config trajectory weights sweep part manifest)
  string(TOUPPER ${t} T)
  add_executable(fuzz_${t} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${t} PRIVATE FUZZ_${T})
  target_link_libraries(fuzz_${t} PRIVATE revreplay_cli)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
