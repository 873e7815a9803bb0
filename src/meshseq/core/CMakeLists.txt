target_sources(meshseq_dec PRIVATE status.cpp crc32.cpp sequence.cpp file.cpp parallel.cpp huge_pages.cpp)
meshseq_add_test(core_test SOURCES core_test.cpp LIBS meshseq_lib)
