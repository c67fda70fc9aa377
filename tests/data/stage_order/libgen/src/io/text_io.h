// A private header of the io stage.
#pragma once
