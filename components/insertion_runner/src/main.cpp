// nsteer_insertion_runner --launch FILE --process NAME [--domain N]
#include <nsteer/dds/component_main.hpp>

int main(int argc, char** argv) { return nsteer::dds::component_main(argc, argv); }
