#The glTF basis coder : principal components of the frames(pca.h) as morph
#targets, quantized and rate - controlled(gltf_basis.h).
target_sources(meshseq_lib PRIVATE pca.cpp gltf_basis.cpp gltf_basis_range.cpp)
meshseq_add_test(basis_test SOURCES basis_test.cpp LIBS meshseq_lib)
