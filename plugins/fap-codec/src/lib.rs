//! MPEG-4 FAP text files (.fap) and the FBA bitstream (.fba) codec.
