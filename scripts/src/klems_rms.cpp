// Relative RMS difference of the Visible Klems matrices of two BSDF files, per
// component: sqrt(sum (a-b)^2 lambda_i lambda_o / sum b^2 lambda_i lambda_o), b the
// reference. Used by scripts/bench-genbsdf to compare sampling errors.
//   klems_rms test.xml reference.xml   ->   one line per shared component
#include <cstdio>

#include <libreduce/xml/xml_reader.h>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: klems_rms test.xml reference.xml\n");
        return 2;
    }
    try {
        const bsdf::BsdfDocument a = bsdf::read_bsdf_document(argv[1]), b = bsdf::read_bsdf_document(argv[2]);
        for (const bsdf::DataBlock& bb : b.blocks) {
            if (!bb.is_matrix() || bb.spectrum != bsdf::Spectrum::Visible) continue;
            const bsdf::DataBlock* ab = a.find(bb.direction, bsdf::Spectrum::Visible);
            if (!ab || !ab->is_matrix()) continue;
            const bsdf::KlemsMatrix &x = ab->matrix(), &y = bb.matrix();
            if (x.values.size() != y.values.size()) continue;
            std::printf("%s %.5f\n", std::string(bsdf::direction_name(bb.direction)).c_str(),
                        bsdf::klems_relative_rms(x, y));
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "klems_rms: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
