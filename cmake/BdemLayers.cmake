# bdem_export_layer(TARGET LAYER): the headers of the library TARGET are those of the source
# folder LAYER (core, parallel, io, drivers), included as "LAYER/<name>.hpp". TARGET exports to
# what links it the folder <build>/layers/LAYER, which holds one entry, LAYER, a link to the source
# folder: a program that links bdem_core sees core/*.hpp and no other folder of the source tree,
# one that links bdem_io sees core/, parallel/ and io/ (through what bdem_io links), and so on up
# the layers. A layer's own sources see only the layers it links, so an include of a higher layer
# does not compile (tests/check_layering.py reports it too, with the rule it breaks).
function(bdem_export_layer target layer)
  set(dir ${PROJECT_BINARY_DIR}/layers/${layer})
  file(MAKE_DIRECTORY ${dir})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${layer} ${dir}/${layer} SYMBOLIC)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${dir}>)
endfunction()
