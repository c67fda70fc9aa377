// Normal-incidence and hemispherical values of every Klems block of BSDF files
// (klems.md §4: dh(i) = sum_o B[o][i] lambda_o, hh = (1/pi) sum_o sum_i B[o][i]
// lambda_o lambda_i), Visible and colour (CIE-X, CIE-Z) alike. Used by
// scripts/check-colour to put genbsdf's results beside Radiance's files.
//   klems_totals file.xml ...   ->   file block spectrum dh_normal hh
#include <cmath>
#include <cstdio>
#include <string>

#include <libreduce/xml/xml_reader.h>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: klems_totals file.xml ...\n");
        return 2;
    }
    try {
        for (int a = 1; a < argc; ++a) {
            const bsdf::BsdfDocument d = bsdf::read_bsdf_document(argv[a]);
            for (const bsdf::DataBlock& b : d.blocks) {
                if (!b.is_matrix()) continue;
                const bsdf::KlemsMatrix& m = b.matrix();
                double dh0 = 0, hh = 0;
                for (int o = 0; o < m.exiting.size(); ++o) {
                    dh0 += m.at(o, 0) * m.exiting.lambda(o);
                    for (int i = 0; i < m.incident.size(); ++i)
                        hh += m.at(o, i) * m.exiting.lambda(o) * m.incident.lambda(i);
                }
                std::printf("%s\t%s\t%s\t%.4f\t%.4f\n", argv[a], std::string(bsdf::direction_name(b.direction)).c_str(),
                            b.wavelength.c_str(), dh0, hh / M_PI);
            }
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "klems_totals: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
