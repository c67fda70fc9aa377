// The curly-brace text of a tensor tree as it appears in ScatteringData
// (spec/tensor-tree.md §5, spec/rttree-reduce.md §7).
//
// encode_tree writes Radiance's reducer layout byte for byte: 4 spaces of
// indentation per depth, single values as "%.6e", grid values as "%.7f" when
// 0.001 <= v < 10 and "%.3e" otherwise.
// decode_tree accepts any valid encoding (other tools' trees, commas between
// values, arbitrary white space, leaves of 2^(R*k) values at any depth).
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

#include <libreduce/core/error.h>
#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

std::string encode_tree(const TensorTree& tree);
// One grid value as encode_tree prints it, into [p, end) (at least 16 chars):
// exactly printf's "%.7f" for 0.001 <= v < 10 and "%.3e" otherwise. Returns the
// end of the text (scripts/check-number-format compares it with printf).
char* format_grid_value(char* p, char* end, float v);
// Streams the encoding (large trees are never held as one string).
void write_tree(std::FILE* out, const TensorTree& tree);
// Streams the encoding of a reduction without storing the tree: the same text
// as write_tree(out, TensorTree::build(...)).
void write_reduced_tree(std::FILE* out, const Reduction& reduction);

// Parses the text. `loc` names the file and the line where the text starts;
// errors report the line of the problem: a token that is not a number, a value
// that is not finite in single precision or negative, a malformed leaf.
TensorTree decode_tree(std::string_view text, int rank, const FileLoc& loc = {});

}  // namespace bsdf
