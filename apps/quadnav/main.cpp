#include <cstdio>
int main() { std::puts("quadnav"); return 0; }
