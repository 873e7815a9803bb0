#!/usr/bin/env bash
# check_avx2_symbols.sh OBJECT: fails when the AVX2 object file
# (klt_products_avx2.cpp) defines a global or weak symbol other than its three
# functions and symbols that name Eigen's renamed namespace (its templates, or
# templates of the standard library instantiated on its types: no other file
# can define those). Any other symbol (an inline or template function of the
# standard library on plain types, instantiated there) would be merged by the
# linker with the baseline build's copy, and the AVX2 one might serve code
# that runs on any x86-64 CPU.
set -euo pipefail
obj=$1
[ -f "$obj" ] || { echo "check_avx2_symbols: $obj not found" >&2; exit 1; }
# Defined symbols with external or weak linkage (upper-case types, u, V, W);
# type information is data, the same in every file that defines it.
bad=$(nm -C --defined-only "$obj" | awk '$2 ~ /^[A-Zuvw]$/ { $1 = ""; print }' |
  grep -v -E 'meshseq_eigen_avx2::|^ [A-Z] meshseq::codec::(rank_update_lower_avx2|transposed_product_avx2|tridiagonalize_avx2)\(|^ V DW\.ref\.__gxx_personality_v0$|^ V typeinfo (name )?for ' || true)
count=$(nm -C --defined-only "$obj" | grep -c 'meshseq_eigen_avx2::' || true)
if [ -n "$bad" ]; then
  echo "check_avx2_symbols: $obj defines symbols the baseline build may define too:" >&2
  echo "$bad" >&2
  exit 1
fi
if [ "$count" = 0 ]; then
  echo "check_avx2_symbols: no Eigen symbol in its renamed namespace in $obj (the rename did not take)" >&2
  exit 1
fi
echo "check_avx2_symbols: $obj defines its three functions and $count of Eigen's, in meshseq_eigen_avx2"
